"""Run a short run of EVERY registered problem and replay it to HTML and GIF from the CLI.

Usage::

    python tools/replay_all.py [--out DIR] [--only NAME ...] [--fps N]

For each name of ``nsmb problems`` (the scene registry) this calls, as subprocesses,
``python -m nsmb run NAME --out DIR/NAME <short settings>`` and then
``python -m nsmb replay DIR/NAME --html DIR/NAME.html --gif DIR/NAME.gif``, and prints a
Markdown table (HTML bytes, frames, GIF frames, wall times). A problem registered
without an entry in :data:`SHORT` is run with ``--t-final 0.1`` and flagged. Exit code 1
if any run or replay fails. (Issue 9: "every problem's run can be replayed to HTML and
GIF from the CLI"; the lean CI tests cover the same paths in tests/viz.)
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: short settings per problem (CLI arguments after `nsmb run NAME --out DIR`), and the
#: replay's --speed (None: the default or the scene's suggestion)
SHORT: dict[str, tuple[list[str], float | None]] = {
    "bouncing-ball": (["--t-final", "1.0"], None),
    "block-incline": (["--t-final", "0.3"], None),
    "disk-incline": (["--t-final", "0.3"], None),
    "newtons-cradle": (["--t-final", "0.2"], 0.25),
    "disk-pile": (["--t-final", "0.5"], None),
    "nonfixed-grasp": (["--t-final", "0.3"], 0.25),
    "nonfixed-grasp-impact": (["--t-final", "0.3"], 0.25),
    "fixed-grasp": (["--t-final", "0.1"], 0.25),
    "ft-impedance-setpoint": (["--t-final", "0.5"], None),
    "ft-impedance-tracking": (["--t-final", "0.5"], None),
    "teleop-contact": (["--t-final", "2.0"], None),
    "teleop-delay": (["--set", "case=fig4.8", "--set", "horizon=60"], None),
    "teleop-robots": (["--set", "part=compare", "--set", "cycles=1"], None),
    "compare-grasps": (["--set", "steps=(0.0, 0.2)", "--set", "t_step=0.11", "--h", "1e-4",
                        "--t-final", "0.14"], 0.1),
}


def _nsmb(args: list[str]) -> tuple[int, str, float]:
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "nsmb", *args], cwd=ROOT, capture_output=True,
                       text=True)
    return p.returncode, (p.stdout + p.stderr).strip(), time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/replay_all")
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--fps", default="15")
    a = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from nsmb.studies import all_scenes

    names = sorted(all_scenes())
    if a.only:
        unknown = set(a.only) - set(names)
        if unknown:
            raise SystemExit(f"unknown problems {sorted(unknown)}; known: {', '.join(names)}")
        names = [n for n in names if n in a.only]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, failed = [], []
    for name in names:
        settings, speed = SHORT.get(name, (["--t-final", "0.1"], None))
        d = out / name
        rc, log, t_run = _nsmb(["run", name, "--out", str(d), *settings])
        if rc != 0:
            failed.append(name)
            rows.append(f"| {name} | run failed (rc {rc}): {log.splitlines()[-1][:80]} |"
                        " | | | |")
            continue
        html, gif = out / f"{name}.html", out / f"{name}.gif"
        rargs = ["replay", str(d), "--html", str(html), "--gif", str(gif), "--fps", a.fps]
        if speed is not None:
            rargs += ["--speed", str(speed)]
        rc, log, t_rep = _nsmb(rargs)
        if rc != 0 or not html.is_file() or not gif.is_file():
            failed.append(name)
            rows.append(f"| {name} | replay failed (rc {rc}): {log.splitlines()[-1][:80]} |"
                        " | | | |")
            continue
        from PIL import Image

        with Image.open(gif) as im:
            n_gif = im.n_frames
        m = re.search(r"MB, (\d+) frames", log)
        frames = m.group(1) if m else "?"
        flag = "" if name in SHORT else " (no SHORT entry: --t-final 0.1)"
        rows.append(f"| {name}{flag} | `{' '.join(settings)}` | {html.stat().st_size:,} | "
                    f"{frames} | {n_gif} | {t_run:.0f} / {t_rep:.0f} |")
        print(f"{name}: ok", file=sys.stderr, flush=True)
    print("| problem | run settings | HTML bytes | HTML frames | GIF frames | "
          "wall s (run / replay) |")
    print("|---|---|---|---|---|---|")
    print("\n".join(rows))
    if failed:
        print(f"\nFAILED: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
