"""The README's animation, ``docs/img/act.gif``, from a trained run folder (it trains nothing itself).

    python benchmarks/make_readme_media.py runs/seed0
    python benchmarks/make_readme_media.py runs/seed0 --commands "push red" "touch ball" --out /tmp/act.gif

Runs ``actionwords act RUN FIRST --then SECOND ...`` (a chain on the command
stream: each command a full window, the arm kept, the objects tidied) in one
scene and writes its video as a GIF over the robot's shoulder, 640 x 480,
with the commands, the namer's output units and each window's verdict on the
frames.  Prints what each command did, and the GIF's size (the README wants
it under about 3 MB).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]
LIMIT_BYTES = 3_000_000


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", metavar="RUN", help="a finished run folder (actionwords train)")
    p.add_argument("--commands", nargs="+", default=["point red", "push cylinder"], metavar="COMMAND",
                   help="the chain, in order (default: 'point red' then 'push cylinder')")
    p.add_argument("--scene", default="red ball, green block, blue cylinder", help="left to right")
    p.add_argument("--seed", type=int, default=None, help="the starting posture's seed (default: the run's)")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    p.add_argument("--out", default=str(ROOT / "docs" / "img" / "act.gif"), help="a .gif file")
    args = p.parse_args(argv)
    from actionwords.experiment.act import act
    from actionwords.experiment.runs import load_run

    try:
        width, height = (int(v) for v in args.size.lower().split("x"))
        if not args.out.endswith(".gif"):
            raise ValueError(f"--out {args.out!r}: a .gif is needed")
        run = load_run(args.run_dir)
        result = act(run, args.commands[0], then=args.commands[1:], scene=args.scene, seed=args.seed,
                     video=args.out, video_size=(width, height))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for c in result["commands"]:
        verdict = "SUCCESS" if c["success"] else "CHANGED" if c["success"] is None else f"FAILED: {c['reason']}"
        print(f'"{c["command"]}": {verdict}; the namer says "{c["sentence"]}"')
    size = Path(result["video"]).stat().st_size
    print(f"wrote {result['video']} ({size / 1e6:.1f} MB, {width}x{height}, scene {result['scene']}, "
          f"seed {result['seed']}, run {args.run_dir})")
    if size > LIMIT_BYTES:
        print(f"warning: over {LIMIT_BYTES / 1e6:.0f} MB; try --size 480x360", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
