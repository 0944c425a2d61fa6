"""``explore.calibration_log``: resuming checks that every record belongs to this search (issue 21: a log mixed from two searches resumed silently)."""


# ------------------------------------------------------------------------ calibration log
def test_calibration_log_resume_checks_every_record(tmp_path, capsys):
    """The header of one targets file's log followed by the records of another's resumed
    and reported their scores as this search's (1 of 1 claims met, truth 0 of 1)."""
    from stzlab.cli import main

    base = ["--vary", "r0", "--range", "r0=1e-3:5e-3:log", "--n-global", "1", "--n-local", "0", "--jobs", "1"]
    logs = {}
    for name, least in (("met", 0), ("unmet", 1000)):
        targets = tmp_path / f"{name}.toml"
        targets.write_text(f"[runs]\nnormal_stress=[8]\nduration=30\n[[target]]\nquantity='n_events'\nmin={least}\n")
        logs[name] = tmp_path / f"{name}.jsonl"
        assert main(["calibrate", str(targets), *base, "--log", str(logs[name])]) == 0
    met, unmet = (logs[k].read_text().splitlines(keepends=True) for k in ("met", "unmet"))
    mixed = tmp_path / "mixed.jsonl"
    mixed.write_text(unmet[0] + "".join(met[1:]))
    before = mixed.read_bytes()
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "unmet.toml"), *base, "--log", str(mixed)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(mixed) in err[0] and "line 2" in err[0] and "another search" in err[0]
    assert mixed.read_bytes() == before
    # the unmet search's own log still resumes, with nothing re-evaluated
    n = len(unmet)
    assert main(["calibrate", str(tmp_path / "unmet.toml"), *base, "--log", str(logs["unmet"])]) == 0
    assert sum('"kind": "eval"' in line for line in logs["unmet"].read_text().splitlines()) == sum(
        '"kind": "eval"' in line for line in unmet
    ) and n <= len(logs["unmet"].read_text().splitlines())


def test_a_log_of_the_version_before_record_ids_still_resumes(tmp_path):
    """Logs written before records carried the header's id (version 2) resume as before."""
    import json

    from stzlab.cli import main

    targets = tmp_path / "t.toml"
    targets.write_text("[runs]\nnormal_stress=[8]\nduration=30\n[[target]]\nquantity='n_events'\nmin=1\n")
    log = tmp_path / "log.jsonl"
    argv = [
        "calibrate",
        str(targets),
        "--vary",
        "r0",
        "--range",
        "r0=1e-3:5e-3:log",
        "--n-global",
        "1",
        "--n-local",
        "0",
        "--jobs",
        "1",
        "--log",
        str(log),
    ]
    assert main(argv) == 0
    recs = [json.loads(line) for line in log.read_text().splitlines()]
    recs[0].update(version=2)
    recs[0].pop("id")
    legacy = [{k: v for k, v in r.items() if k != "log"} for r in recs]
    log.write_text("".join(json.dumps(r) + "\n" for r in legacy))
    n_eval = sum(r["kind"] == "eval" for r in legacy)
    assert main(argv) == 0
    assert sum(json.loads(line)["kind"] == "eval" for line in log.read_text().splitlines()) == n_eval
