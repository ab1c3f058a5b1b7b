"""The knee sample (sample_outputs/knee/): a parametric total knee under an ISO 14243-3-form
walking cycle, solved by ccx 2.20 (knee.frd, ASCII), and its medial-lateral mirror image
(knee_mirror.frd, binary). Expected values come from the imposed motion and load
(sample_outputs/expected.json, written by regenerate.py from knee.py), not from the solver."""

from __future__ import annotations

import json

import numpy as np
import pytest
from clirun import invoke_cli
from paths import sample, sample_script
from wearpost.readers import dat, frd

import wearpost

JOBS = ("knee", "knee_mirror")


def expected() -> dict:
    return json.loads(sample("expected.json").read_text())["knee"]


@pytest.fixture(scope="module")
def knee_module():
    """sample_outputs/knee.py (a script folder, not a package: imported from its path)."""
    return sample_script("knee")


@pytest.fixture(scope="module")
def compartments():
    """Per job and compartment: the history on that *SURFACE and wearpost's frame curves."""
    out = {}
    for job in JOBS:
        path = sample(f"knee/{job}.frd")
        for name in ("MEDIAL", "LATERAL", "BEARING"):
            h = wearpost.read(path, surface=f"{path.with_suffix('.inp')}:{name}")
            out[job, name] = h, wearpost.analyze(h).frames
    return out


def applied_force(e: dict) -> np.ndarray:
    """Axial force at every written frame: the load-in ramp, then the cycle's frames."""
    n = e["frames"]["step1"]
    ramp = [e["load_in_force_N"] * (k + 1) / n for k in range(n)]
    return np.array(ramp + e["axial_force_N"][1:])


@pytest.mark.parametrize("job", JOBS)
def test_deck_regenerates_byte_for_byte(knee_module, job):
    deck = knee_module.build_knee(mirror=job == "knee_mirror")
    assert deck.encode() == sample(f"knee/{job}.inp").read_bytes()


def test_a_wear_loop_deck_seats_the_femur_first_and_is_the_sample_otherwise(knee_module, tmp_path):
    """--seat: one displaced step before the sample's two (the femur pressed down, then held
    by force: it reaches a worn insert), the mesh, surfaces and cycle unchanged."""
    assert knee_module.main(["--seat", "0.3", "-o", str(tmp_path / "seat.inp")]) == 0
    seat = (tmp_path / "seat.inp").read_text()
    shipped = sample("knee/knee.inp").read_text()
    first = seat.index("** ==== step 1: seat")
    assert (
        seat[:first].split("*HEADING")[1]
        == shipped[: shipped.index("** ==== step 1")].split("*HEADING")[1]
    )  # the model: nodes, elements, sets, surfaces, contact, amplitudes
    steps = seat[first:].split("*END STEP")[:-1]
    assert len(steps) == 3 and "FEMUR_REF, 3, 3, -0.3\n" in steps[0]
    assert "*BOUNDARY, OP=NEW" in steps[1] and "*CLOAD\nFEMUR_REF, 3, -168" in steps[1]
    cycle = shipped.split("*END STEP")[1]  # the same walking cycle, its title renumbered
    assert steps[2].split("\n", 2)[2] == cycle.split("\n", 2)[2]


@pytest.mark.parametrize("job", JOBS)
def test_frd_is_the_decks_run(job):
    e = expected()
    inp = sample(f"knee/{job}.inp").read_text().splitlines()
    head = inp[inp.index("*HEADING") + 1]
    start = inp.index("*NODE, NSET=NALL") + 1
    nodes = next(i for i, line in enumerate(inp[start:]) if line.startswith("*"))
    path = sample(f"knee/{job}.frd")
    with open(path, "rb") as fh:
        fh.readline()
        assert fh.readline()[6:].decode().strip() == head == f"wearpost {job}"
    body = "\n".join(inp)

    def nset(name: str) -> np.ndarray:
        ids = body.split(f"*NSET, NSET={name}\n", 1)[1].split("*", 1)[0]
        return np.array([int(v) for v in ids.replace(",", " ").split()])

    data = frd.parse(path)
    # every node but the rigid bodies' reference and rotation nodes (in no element)
    free = np.concatenate([nset(f"{b}_{r}") for b in ("FEMUR", "TRAY") for r in ("REF", "ROT")])
    assert nodes == e["runs"][job]["nodes"]
    np.testing.assert_array_equal(data.node_ids, np.setdiff1d(np.arange(1, nodes + 1), free))
    steps = [f.step for f in data.frames]
    assert [steps.count(s) for s in sorted(set(steps))] == list(e["frames"].values())
    # CONTACT rows only for the deck's TRACK_NODES (the NSET on *CONTACT FILE/OUTPUT)
    for f in data.frames:
        np.testing.assert_array_equal(np.sort(f.node_ids), nset("TRACK_NODES"))


def test_the_cycle_is_written_at_its_time_points_and_slides_within_the_cap(knee_module):
    """Every increment of the cycle ends at a *TIME POINTS time and is written (ccx's own
    incrementation, largest increment 2.5 %), so the flexion sliding between two written
    frames bounds every increment's: within slide_cap of the force (knee.py) to the 2001-
    point grid the cuts are placed on."""
    e = expected()
    data = frd.parse(sample("knee/knee.frd"))
    cycle = np.array([f.time for f in data.frames if f.step == 2]) - 1.0  # after the load-in
    times = np.array(e["cycle_time"])
    np.testing.assert_allclose(cycle, times[1:], rtol=0, atol=2e-5)  # the .frd's 6 digits
    slide = np.abs(np.diff(np.radians(e["flexion_deg"]))) * knee_module.KNEE["R_sag"]
    cap = knee_module.slide_cap(np.array(e["axial_force_N"][1:]))
    assert (slide <= 1.01 * cap).all() and len(cycle) > 40


def test_axial_force_is_recovered_every_frame(compartments):
    e = expected()
    _, frames = compartments["knee", "BEARING"]
    force = applied_force(e)
    # the .dat totals (ccx's own integration points): fz of the two pairs is the applied force
    pairs = dat.read_contact_totals(sample("knee/knee.dat"))
    np.testing.assert_allclose(-sum(p.force[:, 2] for p in pairs), force, rtol=1e-3)
    # wearpost's integral of the nodal CPRESS (rim): measured 0.85-1.19 of it wherever
    # F >= 200 N, the whole cycle's median 0.999 (on the 1 mm slave grid a patch of radius
    # 2-4 mm moving across the nodes swings it by about +-10 % frame to frame; Hertz at 3.3
    # elements per radius: +6 %); 0.81-1.65 at 168 N (contact radius 1.7 mm, under two
    # elements: -14 % at the static load-in), the 1.65 at the flexion reversal (74.3 %),
    # where the tray's AP and IE motion, not in slide_cap, slide 0.63 mm in the increment.
    # Before the increments were cut by sliding (2 a 2.5 % step): up to 3.9x in swing.
    ratio = frames["normal_force"] / force
    loaded = force >= 200.0
    assert 0.84 < ratio[loaded].min() and ratio[loaded].max() < 1.21
    assert 0.8 < ratio.min() and ratio.max() < 1.7
    assert abs(np.median(ratio[e["frames"]["step1"] :]) - 1) < 0.02


def test_run_needs_no_options(tmp_path):
    e = expected()
    r = invoke_cli("run", sample("knee/knee.frd"), "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    cycle = json.loads((tmp_path / "summary.json").read_text())["cycle"]
    # the last step is the cycle, from the load-in step's last frame (its baseline; the
    # summary numbers frames from 1)
    n1, n2 = e["frames"]["step1"], e["frames"]["step2"]
    assert cycle["steps"] == [2] and cycle["increments"] == n2
    assert (cycle["baseline_frame"], cycle["last_frame"]) == (n1, n1 + n2)


def test_mirror_swaps_medial_and_lateral(compartments):
    e = expected()
    force = applied_force(e)
    for name in ("MEDIAL", "LATERAL"):
        h, frames = compartments["knee", name]
        hm, frames_m = compartments["knee_mirror", name]
        # the same node ids at mirrored places: medial at -x in the right knee, +x in the left
        np.testing.assert_allclose(hm.surface.coordinates[:, 0], -h.surface.coordinates[:, 0])
        sign = -1 if name == "MEDIAL" else 1
        assert (sign * h.surface.coordinates[:, 0] > 0).all()
        # per-compartment force and nodal pressure agree to solver round-off (ASCII 6 digits
        # against binary float32): measured 0.6 N of 2600 N; 99.86 % (lateral) and 99.92 %
        # (medial) of the node-frames within 1e-3 MPa, 4-8 rim nodes in 17 and 34 of the 216
        # frames up to 1.47 MPa (7 % of that frame's peak)
        np.testing.assert_allclose(frames_m["normal_force"], frames["normal_force"], rtol=0,
                                   atol=1e-3 * force.max())  # fmt: skip
        dp = np.abs(hm.pressure - h.pressure)
        assert np.quantile(dp, 0.998) < 1e-3 and dp.max() < 2.0


def test_medial_carries_the_lever_rule_share(compartments):
    # the force line 0.07 W medial of the centre, varus-valgus free: F_med / F = 0.615 for
    # contacts at the condyle centres; the contacts' medial-lateral shifts and friction move
    # it a little (measured 0.595-0.616 where F >= 1 kN, .dat normal forces per pair)
    e = expected()
    force = applied_force(e)
    pairs = dat.read_contact_totals(sample("knee/knee.dat"))
    by_slave = {p.slave: p.normal_force for p in pairs}
    share = by_slave["MEDIAL"] / (by_slave["MEDIAL"] + by_slave["LATERAL"])
    loaded = force >= 1000.0
    np.testing.assert_allclose(share[loaded], e["medial_share_lever_rule"], atol=0.03)
