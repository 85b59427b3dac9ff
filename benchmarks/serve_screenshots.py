"""Screenshots of the ``actionwords serve`` page, mid-episode and at its end (docs/img/serve_*.png).

Starts ``actionwords serve RUN`` on a free port, asks ``POST /api/act`` how
many steps the episode takes, opens the page in headless Chromium (Debian's
``/usr/bin/chromium`` through Playwright), sets it up through its address
(scene, seed, command), presses Go and takes a screenshot half way through
the episode and one at its end::

    python benchmarks/serve_screenshots.py RUN [--command "push red"] \\
        [--scene "red ball, green block, blue cylinder"] [--seed 0] [--out docs/img]

The committed pictures were taken with a default ``actionwords train --seed 0`` run and ``--command "point red"``.
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import re
import signal
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path


def start_server(run_dir: str) -> tuple[subprocess.Popen, str]:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    env.setdefault("MUJOCO_GL", "egl")
    proc = subprocess.Popen([sys.executable, "-m", "actionwords", "serve", run_dir, "--port", "0"],
                            stdout=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline()
    m = re.search(r"(http://\S+/)", line)
    if not m:
        proc.kill()
        raise SystemExit(f"the server did not start: {line!r}")
    return proc, m.group(1)


def act(url: str, command: str, scene: str, seed: int) -> dict:
    host, port = urllib.parse.urlsplit(url).hostname, urllib.parse.urlsplit(url).port
    conn = http.client.HTTPConnection(host, port, timeout=120)
    conn.request("POST", "/api/act", json.dumps({"command": command, "scene": scene, "seed": seed}),
                 {"Content-Type": "application/json"})
    resp = conn.getresponse()
    body = json.loads(resp.read())
    if resp.status != 200:
        raise SystemExit(f"/api/act: {body['error']}")
    return body


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", metavar="RUN")
    p.add_argument("--command", default="push red")
    p.add_argument("--scene", default="red ball, green block, blue cylinder")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--speed", type=int, default=5, help="steps per second on the page")
    p.add_argument("--out", default="docs/img")
    p.add_argument("--chromium", default="/usr/bin/chromium")
    args = p.parse_args(argv)
    from playwright.sync_api import sync_playwright

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    proc, url = start_server(args.run_dir)
    try:
        expected = act(url, args.command, args.scene, args.seed)
        mid = max(1, expected["steps"] // 2)
        query = urllib.parse.urlencode({"command": args.command, "scene": args.scene, "seed": args.seed,
                                        "speed": args.speed})
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=args.chromium, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1240, "height": 940})
            page.goto(f"{url}?{query}")
            page.wait_for_function("Number(document.getElementById('view').dataset.frames) >= 1", timeout=60000)
            page.click("#go")
            page.wait_for_function(
                f"Number((document.getElementById('step').textContent.match(/step (\\d+)\\//) || [0, 0])[1]) >= {mid}",
                timeout=120000)
            frames = int(page.get_attribute("#view", "data-frames"))
            page.wait_for_function(f"Number(document.getElementById('view').dataset.frames) > {frames}",
                                   timeout=10000)  # the view has caught up with the words
            page.screenshot(path=str(out / "serve_mid.png"))
            page.wait_for_function("/^(SUCCESS|FAILED)$/.test(document.getElementById('verdict').textContent)",
                                   timeout=120000)
            time.sleep(0.5)  # the last frame decoded
            page.screenshot(path=str(out / "serve_end.png"))
            verdict, reason = page.inner_text("#verdict"), page.inner_text("#reason")
            browser.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    print(f"{args.command!r} in {args.scene!r}, seed {args.seed}: {verdict}: {reason} "
          f"(act: {'SUCCESS' if expected['success'] else 'FAILED'} in {expected['steps']} steps)")
    print(f"wrote {out / 'serve_mid.png'} (step {mid}) and {out / 'serve_end.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
