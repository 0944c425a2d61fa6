"""stzlab.explore.stages: the local searches of a stage run side by side on the worker pool
and take exactly the steps the one-after-another searches take (each Nelder-Mead sequence
depends only on its own evaluations)."""

import pytest

from stzlab.explore import calibrate as C
from stzlab.explore import calibration_log as L
from stzlab.explore import stages as S

CLAIMS = """
[runs]
normal_stress = [8.0]
velocity = 5.0
duration = 40.0

[[target]]
name = "stick-slip"
quantity = "n_events"
runs = [8.0]
min = 3

[[target]]
name = "recurrence"
quantity = "recurrence"
runs = [8.0]
min = 30.0
max = 40.0
"""


def _local_steps(tmp_path, name, jobs, concurrent):
    path = tmp_path / f"{name}.toml"
    path.write_text(CLAIMS)
    claims = C.load_targets(path)
    search = S.Search(
        claims,
        tmp_path / f"{name}.jsonl",
        plan=[("r0", 1, ("r0",))],
        box={"r0": (1e-3, 5e-3, True)},
        jobs=jobs,
        screen=False,
    )
    search.concurrent_local = concurrent
    try:
        search.run(n_global=4, n_local=4, n_starts=2)
    finally:
        search.close()
    recs = [r for r in L.read_log(tmp_path / f"{name}.jsonl") if r.kind == "eval" and r.phase.startswith("local")]
    steps = {}
    for r in sorted(recs, key=lambda r: (r.phase, r.index)):
        steps.setdefault(r.phase, []).append((r.index, round(r.x["r0"], 15), r.score))
    return steps


@pytest.mark.slow  # ~20 evaluations twice: ~40 s wall on the shared 2-core machine
def test_side_by_side_local_searches_take_the_serial_steps(tmp_path):
    serial = _local_steps(tmp_path, "serial", jobs=1, concurrent=False)
    side_by_side = _local_steps(tmp_path, "pooled", jobs=2, concurrent=True)
    assert set(serial) == {"local0", "local1"}  # two starts, both searched
    assert side_by_side == serial
