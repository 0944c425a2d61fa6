"""Parity with xlook's own fits of p655 (xlook repository, example/p655_r).

That file ends with four qi fits of the 100 MPa velocity steps and the results xlook printed
for them. This script runs the bundled p655_r, adds xlook's ``order 1 0 -1`` and the four
fit lines, and compares stzlab's fits with the printed values in units of the printed
standard deviations; it also evaluates the chi-square of stzlab's model at xlook's printed
parameters (forward mode, lambda < 0). Each is done twice: with the r-file as bundled and
without its spike removal ``offset_int 2 4075 4089 y``. Writes reports/xlook_parity.{json,md}.

    PYTHONPATH=. python3 benchmarks/xlook_parity.py
"""

import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from stzlab import data as io  # noqa: E402
from stzlab.data import xlook  # noqa: E402
from stzlab.fitting import xlook_fits  # noqa: E402

DATA = ROOT / "data" / "p655"
#: (label, command without the starting values, starting values, printed values, printed std devs)
FITS = [
    (
        "2.2->22 µm/s, k 1.6e-3, slip (qi_tool.r)",
        "qi_tool.r 1 6 9 24303 24533 25084 24559 0 1e-3 {lam} 0 1.6e-3 2.2 22",
        (0.4877, 0.0067, 0.005, 10),
        (0.487596, 0.006005, 0.004230, 17.745),
        (0.000026, 0.000053, 0.000051, 0.334),
    ),
    (
        "23->232 µm/s, k 1.6e-3, slip (qi.r)",
        "qi.r 1 6 9 25397 25675 26460 25705 0 1e-3 {lam} 0 1.6e-3 23 232",
        (0.4915, 0.0067, 0.005, 10),
        (0.491560, 0.005903, 0.004501, 40.959),
        (0.000037, 0.000062, 0.000059, 0.910),
    ),
    (
        "2.2->22 µm/s, k 1e-3, aging (qi.d)",
        "qi.d 1 6 9 24303 24533 25084 24559 0 1e-3 {lam} 0 1e-3 2.2 22",
        (0.4877, 0.012, 0.01, 10),
        (0.487786, 0.006043, 0.004279, 6.505),
        (0.000043, 0.000113, 0.000109, 0.199),
    ),
    (
        "2.2->22 µm/s, k 1e-3, slip ('Ruina law', command not printed; qi.r assumed)",
        "qi.r 1 6 9 24303 24533 25084 24559 0 1e-3 {lam} 0 1e-3 2.2 22",
        (0.4877, 0.012, 0.01, 10),
        (0.487805, 0.005823, 0.004094, 12.817),
        (0.000041, 0.000098, 0.000094, 0.442),
    ),
]
NAMES = ("mu0", "a", "b", "Dc")


def xlook_iteration(table, req):
    """xlook's own iteration (stzlab.fitting.xlook_fits.xlook_iteration) on this request."""
    rows = slice(req.first, req.last + 1)
    x = table[req.disp].to_numpy(dtype=float)[rows]
    y = table[req.mu].to_numpy(dtype=float)[rows]
    out = xlook_fits.xlook_iteration(req, xlook_fits.window(req, x, y), y, np.ones(len(y)))
    p = out["p"]
    return {"mu0": p[0], "a": p[1], "b": p[2], "Dc": float(np.exp(p[3]))}, out["chisq"], out["iterations"]


def rfile(text, lam, use_printed):
    lines = ["order 1 0 -1"]
    for _, cmd, start, printed, _ in FITS:
        values = printed if use_printed else start
        lines.append(cmd.format(lam=lam) + " " + " ".join(map(str, values)) + " 1 -1")
    cut = text.rindex("\nend")
    return text[: cut + 1] + "\n".join(lines) + "\n" + text[cut + 1 :]


def main():
    base = (DATA / "p655_r").read_text()
    raw = io.read(DATA / "p655intact100l")
    variants = {"bundled": base, "no_spike_removal": base.replace("offset_int 2 4075 4089 y\n", "")}
    tmp = ROOT / "reports" / ".xlook_parity_r"
    report = {}
    for name, text in variants.items():
        rows = []
        requests = []

        def keep(table, req):  # the fit callable, also keeping what the iteration needs
            requests.append((table, req))  # noqa: B023  (used within the loop turn)
            return xlook_fits.fit(table, req)

        for _mode, lam, printed in (("fit", 0.1, False), ("at_xlook", -0.1, True)):
            tmp.write_text(rfile(text, lam, printed))
            rows.append(xlook.run(raw, tmp, fit=keep).fits)
        report[name] = []
        for (label, _, _, printed, sd), fit, fwd, (tab, req) in zip(FITS, *rows, requests):
            replay, replay_chi2, iterations = xlook_iteration(tab, req)
            ours = {n: fit["params"][n]["value"] for n in NAMES}
            report[name].append(
                {
                    "fit": label,
                    "success": fit["success"],
                    "ours": ours,
                    "ours_stderr": {n: fit["params"][n]["stderr"] for n in NAMES},
                    "xlook": dict(zip(NAMES, printed)),
                    "xlook_sd": dict(zip(NAMES, sd)),
                    "diff_in_xlook_sd": {n: (ours[n] - p) / s for n, p, s in zip(NAMES, printed, sd)},
                    "chisqr_ours": fit["chisqr"],
                    "chisqr_at_xlook_params": fwd["chisqr"],
                    "xlook_iteration_replayed": replay,
                    "xlook_iteration_chisqr": replay_chi2,
                    "xlook_iteration_steps": iterations,
                    "replay_diff_in_xlook_sd": {n: (replay[n] - p) / s for n, p, s in zip(NAMES, printed, sd)},
                }
            )
    tmp.unlink()
    (ROOT / "reports" / "xlook_parity.json").write_text(json.dumps(report, indent=2) + "\n")
    lines = [
        "# xlook parity: p655 fits against xlook's printed results",
        "",
        "Generated by `benchmarks/xlook_parity.py`; docs/xlook.md discusses the numbers.",
        "",
    ]
    for name, entries in report.items():
        lines += [
            f"## r-file {name.replace('_', ' ')}",
            "",
            "| fit | mu0 | a | b | Dc [µm] | chi2 ours | chi2 at xlook's values | "
            "xlook's iteration on our model: mu0, a, b, Dc vs printed (sd); chi2; steps |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for e in entries:
            cells = [f"{e['ours'][n]:.6g} vs {e['xlook'][n]:.6g} ({e['diff_in_xlook_sd'][n]:+.1f} sd)" for n in NAMES]
            lines.append(
                f"| {e['fit']} | "
                + " | ".join(cells)
                + f" | {e['chisqr_ours']:.6g} | {e['chisqr_at_xlook_params']:.6g} | "
                + ", ".join(f"{e['replay_diff_in_xlook_sd'][n]:+.1f}" for n in NAMES)
                + f"; {e['xlook_iteration_chisqr']:.6g}; {e['xlook_iteration_steps']} |"
            )
        lines.append("")
    (ROOT / "reports" / "xlook_parity.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
