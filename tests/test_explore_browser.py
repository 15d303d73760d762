"""``dynmanip explore`` in a real, headless Chromium (Debian's ``chromium``, driven by Playwright).

Each test starts the command line on a free port, as a user would, and talks
to it over loopback only.

Page-update latency, as measured here: from the ``pointerdown`` of a click on
the track of a joint-velocity slider (``performance.now()`` in a capturing
listener) to (a) the readouts showing the new state's r* and (b) the end of the
first render that draws the polytope moved: a hook on viser's three.js scene
(``window.__viserMutable``, exposed by viser for such tests) notices the
polytope's new vertices in a render and does a one-pixel ``readPixels`` right
after it, which waits until the renderer (SwiftShader here: no GPU) has drawn
that frame.  The time covers the websocket both ways, the analysis, viser's
client applying the batch and the render.  Ten clicks 0.3 s apart are measured
on a 1280x800 page, then ten ArrowRight presses on the slider's thumb (viser's
keyboard camera controls act on them too: the view turns a little with each
press and the page draws more frames), then ten clicks with viser's
``?fixedDpr=1`` (full resolution throughout; by default viser lowers it to 3/4
after a run of slow frames) and ten with ``?fixedDpr=0.5`` (half resolution);
medians, quartiles, ranges and the scene's size are printed and, with
``DYNMANIP_LATENCY_JSON=FILE``, written to FILE.  The target is 100 ms; the
test asserts only a median under 1 s: on this shared 2-core machine without a
GPU (load average 3-5) the medians were 125-160 ms at 1280x800 and 79-114 ms at
half resolution over five runs, and a loaded CI runner must not fail the suite.

A move costs the page two frames: viser's client applies a scene batch in the
next animation frame (which still draws the old meshes) and its meshes take
the new vertices in the React commit after it, drawn in the frame after that.

Chromium runs with its default flags: ``--use-angle=swiftshader
--enable-unsafe-swiftshader`` put the readouts on the page sooner but let
frames queue in the GPU process, so the drawn frame came later (1.4 s against
0.6 s, measured with a readPixels as above).

``benchmarks/bench_explore.py`` measures the server's side of a move.  Set
``DYNMANIP_SCREENSHOT_DIR`` (e.g. ``docs/images``) to keep the screenshots the
README shows.  Without a Chromium executable the tests skip, saying so.
"""

from __future__ import annotations

import http.client
import json
import os
import re
import selectors
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import dynmanip as dm
from _viser import CAMERA_MESSAGE
from dynmanip.explore._scene import COLORS
from dynmanip.studies.paper import CASE_A_Q

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no Chromium executable found (Debian: apt-get install -y chromium); "
    "the explorer's browser tests need one",
)

STARTUP_TIMEOUT = 90.0  # s: importing pinocchio and viser on a busy 2-core machine
LATENCY_TARGET_MS = 100.0  # issue 13, printed beside the measurement
LATENCY_BOUND_MS = 1000.0  # asserted on the median: ten times the target, the machine is shared


class Served:
    """``dynmanip explore`` running in a subprocess, with the URL it printed."""

    def __init__(self, *args: str) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1", MPLBACKEND="Agg")
        src = str(Path(__file__).resolve().parents[1] / "src")
        env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "dynmanip", "explore", "--no-browser", "--port", "0", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        self.line = self._first_line()
        match = re.fullmatch(r"serving at http://(\S+):(\d+)", self.line)
        assert match, f"unexpected first line {self.line!r}"
        self.host, self.port = match.group(1), int(match.group(2))
        self.url = f"http://{self.host}:{self.port}"

    def _first_line(self) -> str:
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        if not sel.select(STARTUP_TIMEOUT):
            self.proc.kill()
            raise AssertionError(f"no line on stdout in {STARTUP_TIMEOUT} s")
        line = self.proc.stdout.readline()
        if not line:
            raise AssertionError(f"exited with {self.proc.wait()}: {self.proc.stderr.read()}")
        return line.rstrip("\n")

    def stop(self, sig=signal.SIGTERM) -> tuple[int, float, str]:
        """Send ``sig``; return the exit status, the seconds until exit, and stderr."""
        t0 = time.perf_counter()
        self.proc.send_signal(sig)
        try:
            rc = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise
        elapsed = time.perf_counter() - t0
        return rc, elapsed, self.proc.stderr.read()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def serve():
    started: list[Served] = []

    def start(*args: str) -> Served:
        s = Served(*args)
        started.append(s)
        return s

    yield start
    for s in started:
        s.close()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    pw = sync_playwright().start()
    b = pw.chromium.launch(executable_path=CHROMIUM, headless=True)
    yield b
    b.close()
    pw.stop()


class Page:
    """A page of the explorer, with its console errors and the hosts it requested."""

    def __init__(self, browser, url: str) -> None:
        self.page = browser.new_page(viewport={"width": 1280, "height": 800})
        self.errors: list[str] = []
        self.hosts: set[str] = set()
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.hosts.add(r.url.split("/")[2]))
        self.page.goto(url)
        self.page.wait_for_selector("#dm-readouts", timeout=60_000)
        # viser's notice that WebGL runs in software (no GPU here) would cover the scene
        self.page.add_style_tag(content=".mantine-Notifications-root{display:none !important}")

    def text(self, key: str) -> str:
        return self.page.inner_text(f"#dm-{key}")

    def frame(self) -> int:
        return int(self.page.get_attribute("#dm-readouts", "data-frame"))

    def slider_id(self, label: str) -> str:
        """The id of the slider labelled ``label`` (its root element)."""
        tag = self.page.locator("label", has_text=re.compile(f"^{re.escape(label)}$")).first
        return tag.get_attribute("for")

    def slider(self, label: str):
        """The thumb of the slider labelled ``label``."""
        return self.page.locator(f'[id="{self.slider_id(label)}"] [role="slider"]')

    def screenshot(self, name: str, tmp_path: Path) -> Path:
        time.sleep(1.0)  # let the software renderer finish the frame
        path = tmp_path / name
        self.page.screenshot(path=str(path))
        keep = os.environ.get("DYNMANIP_SCREENSHOT_DIR")
        if keep:
            Path(keep).mkdir(parents=True, exist_ok=True)
            shutil.copy(path, Path(keep) / name)
        return path


def _assert_not_blank(path: Path, rgb, *, min_pixels: int = 400) -> None:
    """The scene (left of the control panel) is not one flat colour and shows ``rgb`` blended."""
    import matplotlib.image

    img = matplotlib.image.imread(str(path))[:, :860, :3]
    colours = np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 50, f"{path.name} looks blank ({len(colours)} colours)"
    c = np.asarray(rgb, float) / 255
    # a translucent fill over white: more of the fill's dominant channel than of the others
    k = int(np.argmax(c))
    others = [i for i in range(3) if i != k]
    tinted = (img[..., k] - img[..., others].max(axis=-1) > 0.08).sum()
    assert tinted >= min_pixels, f"{path.name}: the polytope's colour is missing ({tinted} px)"


def _port_is_free(port: int) -> bool:
    with socket.socket() as c:
        refused = c.connect_ex(("127.0.0.1", port)) != 0
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return refused


PROBE = """() => {
  // viser's client exposes its scene for end-to-end tests (window.__viserMutable)
  const m = window.__viserMutable;
  const gl = m.canvas.getContext('webgl2'), pixel = new Uint8Array(4);
  let polytope = null;
  m.scene.traverse((o) => {
    const mat = o.isMesh && o.material;
    if (mat && mat.transparent && mat.color && mat.color.getHexString() === '%s') polytope = o;
  });
  if (!polytope) throw new Error('no polytope mesh in the scene');
  const probe = window.__dm = {input: [], shown: [], drawn: []};
  const mark = () => {
    const a = polytope.geometry.attributes.position.array;
    let s = a.length;
    for (let i = 0; i < Math.min(a.length, 12); i++) s += a[i] * (i + 1);
    return s;
  };
  let last = mark(), changed = false;
  polytope.onAfterRender = () => {
    const s = mark();
    if (s !== last) { last = s; changed = true; }
  };
  m.scene.onAfterRender = () => {
    if (!changed) return;
    changed = false;
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);  // waits for the renderer
    probe.drawn.push(performance.now());
  };
  for (const type of ['pointerdown', 'keydown'])
    window.addEventListener(type, () => probe.input.push(performance.now()), true);
  new MutationObserver(() => {
    const el = document.getElementById('dm-readouts');
    const f = el && +el.dataset.frame;
    if (!f || f === probe.last) return;
    probe.last = f;
    probe.shown.push([f, performance.now(), document.getElementById('dm-radius').textContent]);
  }).observe(document.body, {subtree: true, childList: true, attributes: true});
}"""


def _probe_latency(page) -> None:
    """Record each input event, each new frame's arrival in the readouts (with its r*) and
    the end of the first render that draws the polytope moved."""
    rgb = "".join(f"{c:02x}" for c in COLORS["polytope"])
    page.evaluate(PROBE % rgb)


def _moves(p: Page, uuid: str, arm, count: int, keys: bool) -> list[tuple[float, float]]:
    """Move joint 1's speed ``count`` times, 0.3 s apart: a click on the slider's track,
    alternately right and left of its middle, or (``keys``) an ArrowRight on its thumb.  After
    each, wait for the r* of the new state and its drawn frame.  Returns (ms to the readouts,
    ms to the drawn frame) per move."""
    thumb = p.page.locator(f'[id="{uuid}"] [role="slider"]')
    box = p.page.locator(f'[id="{uuid}"] .mantine-Slider-track').bounding_box()
    out = []
    for k in range(count):
        before, value = p.frame(), thumb.get_attribute("aria-valuenow")
        drawn = p.page.evaluate("window.__dm.drawn.length")
        if keys:
            thumb.press("ArrowRight")
        else:
            x = box["x"] + (0.45 + 0.1 * (k % 2) + 0.01 * k) * box["width"]
            p.page.mouse.click(x, box["y"] + box["height"] / 2)
        p.page.wait_for_function(  # the slider's own value first: it is what was sent
            f"""() => document.querySelector('[id="{uuid}"] [role="slider"]')
                      .getAttribute('aria-valuenow') !== '{value}'"""
        )
        qd1 = float(thumb.get_attribute("aria-valuenow"))
        want = f"{dm.analyze(arm, CASE_A_Q, [qd1, 1.0, 1.0]).radius:.3f}"
        p.page.wait_for_function(
            f"""() => window.__dm.shown.some(([f, t, r]) => f > {before} && r === '{want}')
                      && window.__dm.drawn.length > {drawn}""",
            timeout=30_000,
        )
        probe = p.page.evaluate("window.__dm")
        pressed = probe["input"][-1]
        shown = next(t for f, t, r in probe["shown"] if f > before and r == want)
        out.append((shown - pressed, probe["drawn"][drawn] - pressed))
        time.sleep(0.3)
    return out


def _latency_record(label: str, moves: list[tuple[float, float]], canvas) -> dict:
    drawn = [d for _, d in moves]
    shown = [s for s, _ in moves]
    return {
        "page": label,
        "canvas_px": canvas,  # at the end: viser lowers the resolution while frames are slow
        "drawn_ms": [round(d, 1) for d in drawn],
        "shown_ms": [round(s, 1) for s in shown],
        "median_drawn_ms": round(statistics.median(drawn), 1),
        "quartiles_drawn_ms": [round(float(v), 1) for v in np.percentile(drawn, [25, 75])],
        "median_shown_ms": round(statistics.median(shown), 1),
        "load_average": round(os.getloadavg()[0], 2),
    }


def _report_latency(records: list[dict], capsys) -> None:
    with capsys.disabled():
        print()
        for r in records:
            (q1, q3), d = r["quartiles_drawn_ms"], r["drawn_ms"]
            print(
                f"explorer page update after a move, {r['page']}: median "
                f"{r['median_drawn_ms']:.0f} ms to the drawn frame (quartiles {q1:.0f}-{q3:.0f}, "
                f"range {min(d):.0f}-{max(d):.0f}), {r['median_shown_ms']:.0f} ms to the "
                f"readouts, over {len(d)} moves; target {LATENCY_TARGET_MS:.0f} ms; software "
                f"WebGL, scene {r['canvas_px'][0]}x{r['canvas_px'][1]} px at the end, load "
                f"average {r['load_average']:.1f} on {os.cpu_count()} cores"
            )
    keep = os.environ.get("DYNMANIP_LATENCY_JSON")
    if keep:
        what = (
            "ms from the pointerdown (a click on the track) or keydown (ArrowRight on the "
            "thumb) of a joint-velocity slider to the new r* in the readouts (shown_ms) and "
            "to the end of the first render that draws the moved polytope, after a readPixels "
            "of the scene's canvas in that render (drawn_ms)"
        )
        doc = {"what": what, "target_ms": LATENCY_TARGET_MS, "cpus": os.cpu_count()}
        Path(keep).write_text(json.dumps({**doc, "pages": records}, indent=1) + "\n")


def _measure_latency(p: Page, arm, label: str, *, keys: bool = False) -> dict:
    """Ten moves of joint 1's speed from Figure 1's state, measured, and back to it."""
    expected0 = f"{dm.analyze(arm, CASE_A_Q, [1, 1, 1]).radius:.3f}"
    p.page.wait_for_function(
        f"document.getElementById('dm-radius').textContent === '{expected0}'", timeout=30_000
    )
    _probe_latency(p.page)
    uuid = p.slider_id("joint1 dot")
    thumb = p.slider("joint1 dot")
    if keys:
        thumb.focus()
    moves = _moves(p, uuid, arm, 10, keys)
    qd1 = float(thumb.get_attribute("aria-valuenow"))
    if keys:
        assert qd1 == pytest.approx(1.10)
    assert p.text("radius") == f"{dm.analyze(arm, CASE_A_Q, [qd1, 1, 1]).radius:.3f}"
    # back to Figure 1's state, through the number box beside the slider
    box = p.page.locator(f'[id="{uuid}"]').locator("xpath=..").locator("input[type=text]")
    box.fill("1")
    box.press("Enter")
    box.blur()
    p.page.wait_for_function(
        f"document.getElementById('dm-radius').textContent === '{expected0}'", timeout=30_000
    )
    if keys:
        thumb.blur()
    canvas = p.page.evaluate(
        "() => [window.__viserMutable.canvas.width, window.__viserMutable.canvas.height]"
    )
    return _latency_record(label, moves, canvas)


def test_velocity_slider_updates_radius_in_chromium(serve, browser, tmp_path, capsys):
    s = serve("--robot", "chiacchio3")
    assert s.host == "127.0.0.1"
    arm = dm.chiacchio3()
    p = Page(browser, s.url)
    p.page.wait_for_function(  # Figure 1's state, for the README, before any slow frame
        f"document.getElementById('dm-radius').textContent === "
        f"'{dm.analyze(arm, CASE_A_Q, [1, 1, 1]).radius:.3f}'",
        timeout=30_000,
    )
    shot = p.screenshot("explore-chiacchio3.png", tmp_path)
    _assert_not_blank(shot, COLORS["polytope"])
    records = [_measure_latency(p, arm, "1280x800, clicks")]
    # the keyboard on a slider also turns viser's camera (see the module's docstring)
    records.append(_measure_latency(p, arm, "1280x800, arrow keys", keys=True))
    assert p.errors == [], p.errors
    assert p.hosts == {f"127.0.0.1:{s.port}"}, p.hosts  # nothing fetched from elsewhere
    p.page.close()
    # viser's own URL option: the scene at full resolution throughout (viser otherwise lowers
    # it to 3/4 after a run of slow frames), and at half the resolution, for a slow renderer
    for dpr in ("1", "0.5"):
        p = Page(browser, s.url + f"/?fixedDpr={dpr}")
        records.append(_measure_latency(p, arm, f"1280x800 at ?fixedDpr={dpr}, clicks"))
        assert p.errors == [], p.errors
        p.page.close()
    _report_latency(records, capsys)
    for r in records:
        assert r["median_drawn_ms"] < LATENCY_BOUND_MS, r
    rc, elapsed, err = s.stop(signal.SIGTERM)
    with capsys.disabled():
        print(f"explorer stopped {elapsed:.2f} s after SIGTERM")
    assert rc == 0, err
    assert elapsed < 1.0, f"SIGTERM took {elapsed:.2f} s"
    assert _port_is_free(s.port)


def test_panda_in_3d_with_its_meshes(serve, browser, tmp_path):
    try:
        dm.load_robot("panda")
    except dm.RobotModelError as exc:
        pytest.skip(str(exc))
    s = serve("--robot", "panda")
    p = Page(browser, s.url)
    from dynmanip.explore import presets_for

    preset = presets_for(dm.load_robot("panda"))[0]
    want = f"{dm.analyze(dm.load_robot('panda'), preset.q, preset.qd).radius:.3f}"
    p.page.wait_for_function(
        f"document.getElementById('dm-radius').textContent === '{want}'", timeout=60_000
    )
    shot = p.screenshot("explore-panda.png", tmp_path)
    _assert_not_blank(shot, COLORS["polytope"])
    assert p.errors == [], p.errors
    rc, elapsed, err = s.stop(signal.SIGINT)  # Ctrl-C, with the page still connected
    assert rc == 0, err
    # typically 0.3 s; the bound leaves room for a shared machine (the 1 s target is
    # asserted for SIGTERM in test_velocity_slider_updates_radius_in_chromium)
    assert elapsed < 2.0, f"Ctrl-C took {elapsed:.2f} s"


def test_trajectory_plays_and_the_page_follows_it(serve, browser, tmp_path):
    t = np.linspace(0.0, 2.0, 201)
    q = np.column_stack([-np.pi / 2 + 0.8 * t, 0.4 * np.sin(3 * t), 0.3 * t])
    qd = np.column_stack([np.full_like(t, 0.8), 1.2 * np.cos(3 * t), np.full_like(t, 0.3)])
    path = tmp_path / "trajectory.csv"
    dm.states.States.from_arrays(q, qd, t).write_csv(path, {"phase": np.ones_like(t)})
    s = serve("--robot", "chiacchio3", "--trajectory", str(path))
    p = Page(browser, s.url)
    p.page.get_by_role("button", name="play / pause").click()
    p.page.wait_for_function(
        "document.getElementById('dm-time') && +document.getElementById('dm-time').textContent "
        "> 0.2",
        timeout=30_000,
    )
    p.page.get_by_role("button", name="play / pause").click()
    time.sleep(0.5)  # the last frame of the playback
    shown = p.page.evaluate(
        """() => [document.getElementById('dm-time').parentElement.textContent,
                  document.getElementById('dm-radius').textContent]"""
    )
    i = int(re.search(r"sample (\d+)", shown[0]).group(1))
    assert 0 < i < len(t)
    assert shown[1] == f"{dm.analyze(dm.chiacchio3(), q[i], qd[i]).radius:.3f}"
    assert p.errors == [], p.errors
    rc, _, err = s.stop()
    assert rc == 0, err


def _get(port: int, path: str) -> int:
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    c.request("GET", path)  # the path as written: no client-side normalisation
    status = c.getresponse().status
    c.close()
    return status


def _listeners(port: int) -> list[str]:
    """Local addresses listening on ``port``, from /proc/net/tcp{,6} (hex, as the kernel writes)."""
    out = []
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(name):
            continue
        for row in Path(name).read_text().splitlines()[1:]:
            local, state = row.split()[1], row.split()[3]
            addr, hexport = local.rsplit(":", 1)
            if state == "0A" and int(hexport, 16) == port:  # 0A: LISTEN
                out.append(addr)
    return out


def test_security_loopback_and_assets_only(serve):
    s = serve("--robot", "chiacchio3")  # no --host: the default
    if os.path.exists("/proc/net/tcp"):
        assert _listeners(s.port) == ["0100007F"]  # 127.0.0.1 only, no IPv6, no 0.0.0.0
    with socket.socket() as c:  # another loopback address reaches nothing
        assert c.connect_ex(("127.0.0.2", s.port)) != 0
    assert _get(s.port, "/") == 200
    for path in (
        "/../../../../etc/passwd",
        "/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
        "/..%2f..%2f..%2fetc%2fpasswd",
        "/src/dynmanip/__init__.py",
        "/index.html/../../_viser.py",
        "/nonexistent.js",
        "//etc/passwd",
    ):
        assert _get(s.port, path) == 404, path
    rc, _, err = s.stop()
    assert rc == 0, err


def _drain(ws, seconds: float) -> int:
    """Bytes received on ``ws`` within ``seconds`` (raises if the server closed it)."""
    got, end = 0, time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        try:
            got += len(ws.recv(timeout=left))
        except TimeoutError:
            break
    return got


def test_garbage_websocket_messages_are_ignored_and_logged(serve, browser):
    """Garbage on one connection: logged and skipped; that connection, the server and a page
    in Chromium (another client) go on working."""
    import msgspec
    import viser
    from websockets.sync.client import connect

    s = serve("--robot", "chiacchio3")
    p = Page(browser, s.url)
    uuid = p.page.locator("label", has_text=re.compile(r"^joint1 dot$")).first.get_attribute("for")
    update = {"type": "GuiUpdateMessage", "uuid": uuid}
    garbage = [
        b"\x00\xffnot msgpack",  # not msgpack
        "a text frame",  # viser's client sends binary frames only
        msgspec.msgpack.encode({"type": "NoSuchMessage", "x": 1}),  # unknown type
        msgspec.msgpack.encode({"type": "GuiUpdateMessage"}),  # fields missing
        msgspec.msgpack.encode({**update, "updates": {"value": "fast"}}),  # value: wrong type
        msgspec.msgpack.encode({**update, "updates": {"no_such_property": 1.0}}),
        msgspec.msgpack.encode({**update, "updates": 5}),  # updates: not a mapping
        msgspec.msgpack.encode([1, 2, 3]),  # msgpack, not a mapping
    ]
    protocol = [f"viser-v{viser.__version__}"]
    with connect(f"ws://127.0.0.1:{s.port}", subprotocols=protocol) as ws:
        assert _drain(ws, 2.0) > 0  # the scene, as a page gets it
        ws.send(msgspec.msgpack.encode(CAMERA_MESSAGE))  # viser counts a client from it
        for g in garbage:
            ws.send(g)
        time.sleep(0.5)
        assert s.proc.poll() is None, "the server died"
        # the same connection still works: a valid move on it reaches the page in Chromium
        ws.send(msgspec.msgpack.encode({**update, "updates": {"value": 2.5}}))
        want = f"{dm.analyze(dm.chiacchio3(), CASE_A_Q, [2.5, 1.0, 1.0]).radius:.3f}"
        p.page.wait_for_function(
            f"document.getElementById('dm-radius').textContent === '{want}'", timeout=30_000
        )
        assert _drain(ws, 1.0) > 0  # and the new frame reaches this connection too
    assert _get(s.port, "/") == 200
    assert p.errors == [], p.errors
    rc, _, err = s.stop()
    assert rc == 0, err
    lines = err.splitlines()
    assert "Traceback" not in err, err
    assert all(line.startswith("dynmanip explore:") for line in lines), err
    assert sum("ignored a malformed message" in line for line in lines) == 5, err
    assert sum("could not be applied" in line for line in lines) == 3, err
    assert "closed a connection" not in err, err


def test_other_host_is_explicit_and_warned(serve):
    s = serve("--robot", "chiacchio3", "--host", "127.0.0.2")
    assert s.host == "127.0.0.2"
    with socket.socket() as c:
        assert c.connect_ex(("127.0.0.1", s.port)) != 0  # bound where asked, nowhere else
    rc, _, err = s.stop()
    assert rc == 0
    assert "no authentication" in err
