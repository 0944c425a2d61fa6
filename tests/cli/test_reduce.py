"""``stzlab reduce``: a failed run keeps the existing output; a bad recipe number is named by recipe, step and parameter (issue 11)."""

import hashlib
import os
import subprocess

import pytest

from stzlab.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


P655 = os.path.join(ROOT, "data", "p655", "p655intact100l")


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err):
    return err.count("\n") == 1 and "Traceback" not in err


def digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


@pytest.mark.parametrize("steps", ["missing_dir/s.json", "R.csv", "{input}", "s.txt"])
def test_4_failing_reduce_keeps_the_existing_out(tmp_path, capsys, steps):
    """Issue 11: failing reduce keeps the existing out."""
    recipe = tmp_path / "r.toml"
    recipe.write_text('[[steps]]\nstep = "friction"\nshear = "vert_load"\nnormal = "hor_load"\n')
    out = tmp_path / "R.csv"
    out.write_text("precious\n")
    source = tmp_path / "p655"
    os.symlink(P655, source)
    steps = str(source) if steps == "{input}" else str(tmp_path / steps)
    code, _, err = run(capsys, "reduce", source, "--recipe", recipe, "--out", out, "--steps-json", steps)
    assert code == 2 and one_line(err)
    assert out.read_text() == "precious\n" and digest(P655) == digest(source)


def test_4_reduce_with_an_immutable_steps_json_keeps_the_existing_out(tmp_path, capsys):
    """Issue 11: reduce with an immutable steps json keeps the existing out."""
    recipe = tmp_path / "r.toml"
    recipe.write_text('[[steps]]\nstep = "friction"\nshear = "vert_load"\nnormal = "hor_load"\n')
    out, steps = tmp_path / "R.csv", tmp_path / "s.json"
    out.write_text("precious\n")
    steps.write_text("{}\n")
    steps.chmod(0o444)
    locked = not os.access(steps, os.W_OK) or subprocess.run(["chattr", "+i", steps]).returncode == 0
    if not locked:
        pytest.skip("cannot make a file read-only for this user")
    try:
        code, _, err = run(capsys, "reduce", P655, "--recipe", recipe, "--out", out, "--steps-json", steps)
    finally:
        subprocess.run(["chattr", "-i", steps], capture_output=True)
    assert code == 2 and "read-only" in err and out.read_text() == "precious\n"


def test_bad_recipe_number_names_recipe_step_and_parameter(tmp_path, capsys):
    """Issue 11: bad recipe number names recipe step and parameter."""
    recipe = tmp_path / "r.toml"
    recipe.write_text(
        '[[steps]]\nstep = "friction"\nshear = "vert_load"\nnormal = "hor_load"\n'
        '[[steps]]\nstep = "gain"\ncolumn = "vert_load"\ngain = [1, 2]\n'
    )
    code, _, err = run(capsys, "reduce", P655, "--recipe", recipe, "--out", tmp_path / "o.csv")
    assert code == 2 and one_line(err) and f"{recipe}: step 2" in err and "gain = [1, 2] must be a finite number" in err
