"""The animation page in a real browser: headless Chromium opens the page that
examples/animate.py writes for the first waypoint move of S2, and

* the page loads with no console error, no script error and no request but the page itself;
* the numbers beside the view are the CSV's angles at the time shown;
* screenshots at rest (t = 0.25 s, the plate level at (0, 0)) and at the first waypoint
  (t = 1.25 s, (0.15, -0.1) rad) are not blank and differ where the plate is, while the base,
  which does not move, is the same in both.

Needs Chromium (Debian package `chromium`) and the playwright package; without them the test is
skipped with a line saying what to install, except under REQUIRE_CHROMIUM=1 (`.ci/run`, which
installs it), where it fails.
"""
import io
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import write_csv

from conftest import CLOSED_LOOP, REPO_ROOT

sys.path.insert(0, str(REPO_ROOT / "examples"))
import animation_gif  # noqa: E402

# S2's first move (examples/reference_scenario.py): hold (0, 0) until 0.5 s, move to
# (0.15, -0.1) rad in 0.5 s, hold.
S2_START = {"ctrl.traj.mode": 3}
STOP_TIME = 1.5
AT_REST = 0.25
AT_WAYPOINT = 1.25


def browser_or_skip():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if sync_playwright is None or animation_gif.chromium_path() is None:
        if os.environ.get("REQUIRE_CHROMIUM") == "1":
            pytest.fail(f"{animation_gif.MISSING}; REQUIRE_CHROMIUM=1", pytrace=False)
        pytest.skip(animation_gif.MISSING)
    return sync_playwright


@pytest.fixture(scope="module")
def s2_page(tmp_path_factory):
    """(page path, result array) of S2's first move, written by examples/animate.py."""
    if not CLOSED_LOOP.is_file():
        pytest.fail(f"{CLOSED_LOOP} not found: build it with `cargo xtask fmu`", pytrace=False)
    out = tmp_path_factory.mktemp("animation")
    result = simulate_fmu(str(CLOSED_LOOP), stop_time=STOP_TIME, output_interval=1e-3, start_values=S2_START,
                          output=["phi[1]", "phi[2]", "phi_des[1]", "phi_des[2]", "p[1]", "p[2]", "p[3]"])
    csv = out / "s2_first_move.csv"
    write_csv(str(csv), result)
    page = out / "s2_first_move.html"
    subprocess.run([sys.executable, str(REPO_ROOT / "examples" / "animate.py"), str(csv), "--out", str(page),
                    "--fmu", str(CLOSED_LOOP)], check=True)
    return page, result


def test_animate_refuses_a_missing_result_with_a_message():
    done = subprocess.run([sys.executable, str(REPO_ROOT / "examples" / "animate.py"), "/nonexistent.csv"],
                          capture_output=True, text=True)
    assert done.returncode != 0
    assert "no result file" in done.stderr


@pytest.mark.parametrize("setting, words", [
    ("plant.bogus=1", ["--set plant.bogus=1", "not a physical parameter", "plant.NAME", "r_t"]),
    ("plant.r_t=nan", ["--set plant.r_t=nan", "r_t = NaN must be positive"]),
    ("plant.r_t=-1", ["--set plant.r_t=-1", "r_t = -1 must be positive"]),
    ("plant.kappa0=1", ["--set plant.kappa0=1", "kappa0 = 1 must lie in [0, 1)"]),
])
def test_animate_refuses_a_parameter_the_plant_does_not_have_or_cannot_take(tmp_path, setting, words):
    csv = tmp_path / "run.csv"
    csv.write_text('"time","phi[1]","phi[2]"\n0,0,0\n0.1,0.01,0\n')
    page = tmp_path / "run.html"
    done = subprocess.run([sys.executable, str(REPO_ROOT / "examples" / "animate.py"), str(csv), "--out", str(page),
                           "--set", setting], capture_output=True, text=True)
    assert done.returncode != 0
    for word in words:
        assert word in done.stderr, done.stderr
    assert not page.exists()


def scene_data(page):
    """The JSON block of an animation page."""
    text = Path(page).read_text()
    start = text.index('<script type="application/json" id="scene-data">') + len(
        '<script type="application/json" id="scene-data">')
    return json.loads(text[start:text.index("</script>", start)])


def test_fmi3_result_and_fmu_give_the_page_of_the_same_run(tmp_path):
    """An FMI 3 result (fmpy writes the arrays phi, p as space-separated cells) and the FMI 3
    FMU's start values: the page holds the CSV's angles, and the same geometry as the model's
    defaults (the first frame's plate points equal those of a page made without --fmu)."""
    fmu3 = CLOSED_LOOP.parent / "fmi3" / CLOSED_LOOP.name
    result = simulate_fmu(str(fmu3), stop_time=0.1, output_interval=1e-2, output=["phi", "p"])
    csv = tmp_path / "fmi3.csv"
    write_csv(str(csv), result)
    assert '"phi"' in csv.read_text().splitlines()[0]
    pages = {}
    for name, extra in (("with_fmu", ["--fmu", str(fmu3)]), ("defaults", []), ("set", ["--set", "plant.r_t=0.06"])):
        pages[name] = tmp_path / f"{name}.html"
        subprocess.run([sys.executable, str(REPO_ROOT / "examples" / "animate.py"), str(csv), "--out",
                        str(pages[name])] + extra, check=True)
    data = scene_data(pages["with_fmu"])
    assert data["t"] == pytest.approx(list(result["time"]))
    assert np.allclose(np.reshape(data["phi"], (-1, 2)), result["phi"], atol=1e-6)
    assert data["top"] == scene_data(pages["defaults"])["top"]
    assert data["phi_des"] is None and data["pressure_bar"] is not None
    # The footer says where the geometry comes from: "the model's defaults" only when nothing
    # changed it.
    assert "geometry: the start values of PneumaticRobot.fmu." in pages["with_fmu"].read_text()
    assert "geometry: the model's defaults." in pages["defaults"].read_text()
    changed = pages["set"].read_text()
    assert "geometry: --set plant.r_t=0.06 over the model's defaults." in changed
    assert "geometry: the model's defaults." not in changed
    # The --set radius is the plate's: at the first frame (phi = 0 within 1e-6 rad) the top
    # attachment points lie 0.06 m from the joint's axis.
    first = scene_data(pages["set"])
    assert np.abs(first["phi"][:2]).max() < 1e-6
    radii = np.hypot(first["top"][0:9:3], first["top"][1:9:3])
    assert radii == pytest.approx([0.06] * 3, abs=2e-5)


def plate_box(corners, margin, shape):
    xs = [c[0] for c in corners]
    ys = [c[1] for c in corners]
    x0, x1 = max(int(min(xs)) - margin, 0), min(int(max(xs)) + margin, shape[1])
    y0, y1 = max(int(min(ys)) - margin, 0), min(int(max(ys)) + margin, shape[0])
    return slice(y0, y1), slice(x0, x1)


def test_the_documented_page_sizes_hold(s2_page):
    """docs/animation_and_cross_check.md: "the script, about 0.57 MB, plus about 0.3 kB per frame"."""
    from conftest import assert_rounds_to
    page_path, _ = s2_page
    guide = " ".join((REPO_ROOT / "docs" / "animation_and_cross_check.md").read_text(encoding="utf-8").split())
    script_mb, frame_kb = re.search(r"the script, about (\S+) MB, plus about (\S+) kB per frame", guide).groups()
    script = (REPO_ROOT / "target" / "web" / "scene.js").stat().st_size
    frames = round(STOP_TIME / 0.005) + 1
    assert_rounds_to(script_mb, script / 1e6, "the guide's script size")
    assert_rounds_to(frame_kb, (page_path.stat().st_size - script) / frames / 1e3, "the guide's size per frame")


def test_page_in_headless_chromium(s2_page):
    sync_playwright = browser_or_skip()
    from PIL import Image

    page_path, result = s2_page
    errors, requests = [], []
    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        context = animation_gif.launch(p, profile)
        context.on("request", lambda r: requests.append(r.url))
        page = context.new_page()
        page.on("console", lambda m: errors.append(f"console: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
        page.goto(page_path.resolve().as_uri())
        animation_gif.wait_until_ready(page)
        # The 3D view is what lies left of the panel (at least 300 px, wider for long lines).
        view_width = int(page.evaluate("document.getElementById('panel').getBoundingClientRect().left"))
        shots, corners, readouts = {}, {}, {}
        for t in (AT_REST, AT_WAYPOINT):
            page.evaluate("t => window.animation.seek(t)", t)
            corners[t] = page.evaluate("window.animation.plateCorners()")
            readouts[t] = page.inner_text("#readout")
            shots[t] = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=float)
        context.close()

    assert errors == [], errors
    assert requests == [page_path.resolve().as_uri()], f"requests beyond the page itself: {requests}"

    # The readout shows the CSV's angles (degrees, two decimals) at the times shown.
    for t, text in readouts.items():
        k = int(np.argmin(np.abs(result["time"] - t)))
        for j in (1, 2):
            line = next(ln for ln in text.splitlines() if ln.startswith(f"phi{j}"))
            shown = float(line.split()[1])
            assert shown == pytest.approx(np.degrees(result[f"phi[{j}]"][k]), abs=0.011), (t, line)

    rest, moved = shots[AT_REST], shots[AT_WAYPOINT]
    for shot in (rest, moved):
        # Not blank: the 3D view holds many colours, not one fill.
        view = shot[:, :view_width]
        assert view.std(axis=(0, 1)).max() > 20
        assert len(np.unique(view.reshape(-1, 3), axis=0)) > 200

    difference = np.abs(moved - rest).sum(axis=2) > 30
    box = plate_box(corners[AT_REST] + corners[AT_WAYPOINT], 6, difference.shape)
    changed_at_plate = difference[box].mean()
    # The plate tilted by 0.15 and -0.1 rad: a good share of the pixels around it changed.
    assert changed_at_plate > 0.05, changed_at_plate
    # The plate's projected corners moved by several pixels.
    shift = max(np.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(corners[AT_REST], corners[AT_WAYPOINT]))
    assert shift > 3, corners
    # The view's bottom strip (the base plate and the floor) does not move.
    height = difference.shape[0]
    assert difference[int(0.9 * height):, :view_width].mean() < 0.01


def test_page_without_webgl_says_what_is_missing_and_what_to_do(s2_page):
    """Chromium with WebGL turned off: the view holds a message naming WebGL and what to do,
    no script error, and the panel still shows the CSV's angles."""
    sync_playwright = browser_or_skip()
    from PIL import Image

    page_path, result = s2_page
    no_webgl = [a for a in animation_gif.CHROMIUM_ARGS if "swiftshader" not in a] + [
        "--disable-webgl", "--disable-3d-apis"]
    errors = []
    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        context = animation_gif.launch(p, profile, args=no_webgl)
        page = context.new_page()
        page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
        page.goto(page_path.resolve().as_uri())
        animation_gif.wait_until_ready(page)
        webgl = page.evaluate("window.animation.webgl")
        page.evaluate("t => window.animation.seek(t)", AT_WAYPOINT)
        message = page.locator("#no-webgl")
        visible = message.is_visible()
        text = message.inner_text()
        box = message.bounding_box()
        readout = page.inner_text("#readout")
        canvases = page.evaluate("document.querySelectorAll('canvas').length")
        shot = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=int)
        context.close()

    assert errors == [], errors
    assert webgl is False and canvases == 0
    assert visible, "the no-WebGL message is hidden"
    for words in ("WebGL", "hardware acceleration", "another browser", "--use-angle=swiftshader"):
        assert words in text, text
    # The message is on the screen: its box is inside the view and drawn in its fill colour
    # (#fff4e5) with dark text on it.
    assert box["width"] > 200 and box["height"] > 100 and box["x"] >= 0
    region = shot[int(box["y"]):int(box["y"] + box["height"]), int(box["x"]):int(box["x"] + box["width"])]
    fill = (np.abs(region - [0xff, 0xf4, 0xe5]).sum(axis=2) < 8).mean()
    dark = (region.sum(axis=2) < 300).mean()
    assert fill > 0.5 and dark > 0.01, (fill, dark)
    # The numbers still follow the CSV.
    k = int(np.argmin(np.abs(result["time"] - AT_WAYPOINT)))
    line = next(ln for ln in readout.splitlines() if ln.startswith("phi1"))
    assert float(line.split()[1]) == pytest.approx(np.degrees(result["phi[1]"][k]), abs=0.011), line


def test_numbers_panel_fits_a_1400_by_900_window_without_horizontal_scrolling(s2_page):
    sync_playwright = browser_or_skip()
    page_path, _ = s2_page
    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        context = animation_gif.launch(p, profile, viewport={"width": 1400, "height": 900})
        page = context.new_page()
        page.goto(page_path.resolve().as_uri())
        animation_gif.wait_until_ready(page)
        widths = []
        # Both signs of the angles and the reference column: the readout's widest lines.
        for t in (AT_REST, AT_WAYPOINT):
            page.evaluate("t => window.animation.seek(t)", t)
            widths.append(page.evaluate("""() => {
                const panel = document.getElementById('panel');
                const readout = document.getElementById('readout');
                return {page: document.documentElement.scrollWidth,
                        panel: [panel.scrollWidth, panel.clientWidth],
                        readout: [readout.scrollWidth, readout.clientWidth]};
            }"""))
        context.close()
    for w in widths:
        assert w["page"] <= 1400, w
        assert w["panel"][0] <= w["panel"][1], w
        assert w["readout"][0] <= w["readout"][1], w
