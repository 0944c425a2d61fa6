"""``data.plausible``: a constant normal stress given in Pa is refused (found trying the product as a new user)."""

from tests.helpers import lab_record as _record
from tests.helpers import run_cli as _cli


def test_a_normal_stress_option_in_pa_is_refused(tmp_path):
    """`--normal-stress 8e6` (Pa typed for MPa): refused in one line, as simulate refuses it."""
    run = _cli("events", _record(tmp_path), "--normal-stress", "8e6")
    assert run.returncode == 2 and "give it in MPa" in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
