"""GIFs of animation pages: screenshots of `cargo xtask animate` pages in headless Chromium.

    python examples/animation_gif.py PAGE.html OUT.gif [PAGE2.html OUT2.gif ...]

Opens each page in headless Chromium (the Debian package, /usr/bin/chromium, driven by
playwright; no browser is downloaded), steps the page's clock with its `window.animation.seek`
at GIF_FPS frames per second of the run, takes a screenshot of each frame and assembles them with
Pillow. `cargo xtask demo` makes docs/images/s1_animation.gif and s2_animation.gif this way.

Also the helpers the browser test (tests/python/test_animation.py) shares: where Chromium is and
how it is started.
"""
import io
import os
import shutil
import sys
from pathlib import Path

# Frames per second of the run in the GIF, played back in real time.
GIF_FPS = 10
# The page's size in the GIF, pixels (the 3D view and the panel with the numbers, 300 px or
# wider to fit its lines).
VIEWPORT = {"width": 820, "height": 420}
# Colours of the GIF palette: enough for the shaded plate and the pressure colours.
PALETTE_COLOURS = 192

# Headless, software WebGL (SwiftShader), and none of the background traffic Chromium starts on
# its own (a closed network refuses it, and the test counts every request).
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-default-apps",
    "--disable-extensions",
]


def chromium_path():
    """The Chromium executable (CHROMIUM, else `chromium` on PATH), or None."""
    return os.environ.get("CHROMIUM") or shutil.which("chromium")


MISSING = (
    "headless Chromium is needed: apt-get install chromium (Debian), and the Python package "
    "playwright from tests/python/requirements.txt"
)


def launch(playwright, user_data_dir, args=CHROMIUM_ARGS, viewport=VIEWPORT):
    """A persistent context of the system Chromium in a fresh profile directory."""
    return playwright.chromium.launch_persistent_context(
        str(user_data_dir),
        executable_path=chromium_path(),
        headless=True,
        args=args,
        viewport=viewport,
        # The page's Content-Security-Policy forbids every fetch and `eval`; playwright's
        # scripting needs `eval`. With the policy lifted, a request the page tried would go out
        # (and the browser test would see it), so this makes the test stricter, not weaker.
        bypass_csp=True,
    )


def wait_until_ready(page):
    page.wait_for_function("window.animation && window.animation.ready", timeout=60_000)


def frames(page, times):
    """Screenshots (PNG bytes) of the page at the run's times `times`."""
    shots = []
    for t in times:
        page.evaluate("t => window.animation.seek(t)", t)
        shots.append(page.screenshot())
    return shots


def write_gif(shots, out):
    from PIL import Image

    images = [Image.open(io.BytesIO(s)).convert("RGB") for s in shots]
    # One palette for every frame, so the colours do not flicker: from a strip of the first,
    # middle and last frames, which between them hold the run's muscle colours.
    samples = [images[0], images[len(images) // 2], images[-1]]
    strip = Image.new("RGB", (samples[0].width, samples[0].height * len(samples)))
    for k, im in enumerate(samples):
        strip.paste(im, (0, k * im.height))
    palette = strip.quantize(colors=PALETTE_COLOURS, method=Image.Quantize.MAXCOVERAGE)
    frames_p = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    out.parent.mkdir(parents=True, exist_ok=True)
    frames_p[0].save(out, save_all=True, append_images=frames_p[1:], duration=int(1000 / GIF_FPS), loop=0,
                     optimize=True)


def main(argv):
    if len(argv) < 2 or len(argv) % 2:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if sync_playwright is None or chromium_path() is None:
        print(f"SKIP: GIFs not made: {MISSING}", file=sys.stderr)
        return 0
    import tempfile

    pairs = [(Path(argv[k]), Path(argv[k + 1])) for k in range(0, len(argv), 2)]
    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        context = launch(p, profile)
        for page_path, out in pairs:
            if not page_path.is_file():
                print(f"error: no page {page_path}", file=sys.stderr)
                return 1
            page = context.new_page()
            page.goto(page_path.resolve().as_uri())
            wait_until_ready(page)
            start = page.evaluate("window.animation.start")
            duration = page.evaluate("window.animation.duration")
            count = int(duration * GIF_FPS) + 1
            write_gif(frames(page, [start + k / GIF_FPS for k in range(count)]), out)
            print(f"wrote {out} ({count} frames, {out.stat().st_size} bytes)")
            page.close()
        context.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
