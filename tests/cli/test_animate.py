"""The Meshcat animation: one standalone HTML file, checked in headless Chromium (installed by .ci/run).

Without a Chromium on the PATH the two browser tests are skipped with the
reason; with ``ARM_DRAKE_REQUIRE_BROWSER=1`` (which ``.ci/run`` sets after
installing it) they fail instead, so CI never skips them.
"""

import base64
import re
import socket
from urllib.parse import urlparse

import numpy as np
import pytest

from arm_drake.cli import main
from arm_drake.config import load_scenario
from arm_drake.experiments.animation import FRAME_RATE, record_animation

@pytest.fixture(scope="module")
def animation():
    return record_animation(load_scenario(), "step", 2, 0.3, duration=2.0)


def _js_errors(console):
    return [ln for ln in console if "Uncaught" in ln or re.search(r'"(\w*Error|error)\b', ln)]


def test_the_html_is_self_contained_and_holds_the_recorded_frames(animation):
    html = animation.html
    assert html.lstrip().startswith("<!DOCTYPE html>")
    # no script, style or image from elsewhere: everything inline or a data: URI
    assert not re.search(r'<(script|link|img|iframe|source)\b[^>]*\b(src|href)\s*=', html, re.I)
    assert not re.search(r'url\(\s*["\']?(https?:)?//', html) and not re.search(r'@import', html)
    assert not re.search(r'fetch\(\s*["\'](https?:|//)', html)
    assert html.count('fetch("data:') >= 1
    blobs = [base64.b64decode(b) for b in re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)', html)]
    anim = [b for b in blobs if b"set_animation" in b]
    assert len(anim) == 1
    for link in (b"/link1", b"/link2", b"/link3"):
        assert link in anim[0]
    # a keyframe ("time") per frame on each track: 2 s at 30 fps, for every moving body
    assert anim[0].count(b"time") >= 3 * 2 * FRAME_RATE * 2.0
    assert animation.frames == int(2.0 * FRAME_RATE) + 1


def test_meshcat_listened_on_localhost_only_and_is_closed(animation):
    url = urlparse(animation.url)
    assert url.hostname == "localhost"
    with pytest.raises(OSError):
        socket.create_connection(("localhost", url.port), timeout=2).close()


@pytest.mark.slow
def test_headless_chromium_renders_the_arm_without_javascript_errors(animation, tmp_path, chromium):
    page = tmp_path / "anim.html"
    page.write_text(animation.html, encoding="utf-8")
    console = chromium.render(page, tmp_path / "shot.png", webgl=True)
    assert _js_errors(console) == [], console
    import matplotlib.image

    img = matplotlib.image.imread(tmp_path / "shot.png")[..., :3]
    assert img.std() > 0.02  # not blank
    # the links are blue (0.2, 0.4, 0.8): a few hundred pixels of them
    blue = (img[..., 2] > img[..., 0] + 0.25) & (img[..., 2] > 0.5)
    assert blue.sum() > 1500, blue.sum()  # framed: the arm fills a good part of the view (~200 px before)
    # the target marker (red) is on screen, and the controls opened themselves
    red = (img[..., 0] > 0.5) & (img[..., 0] > img[..., 2] + 0.3) & (img[..., 1] < 0.3)
    assert red.sum() > 20, red.sum()
    dom = chromium.run(tmp_path / "dom.profile", "--dump-dom", f"file://{page}", webgl=True).stdout
    # dat.GUI's button (the page's script holds both words, its button only the current one)
    assert ">Close Controls<" in dom and ">Open Controls<" not in dom


def test_the_check_would_see_a_javascript_error(tmp_path, chromium):
    # the same check on a page that throws: it must fail there, or the test above proves nothing
    page = tmp_path / "bad.html"
    page.write_text("<html><body><script>undefinedFunction();</script></body></html>", encoding="utf-8")
    assert _js_errors(chromium.render(page, tmp_path / "bad.png", webgl=True))


def test_cli_writes_the_page_and_rejects_bad_input(tmp_path, capsys):
    assert main(["animate", "--experiment", "disturbance", "--duration", "1.0", "--out", str(tmp_path)]) == 0
    page = tmp_path / "animation_disturbance.html"
    assert page.stat().st_size > 100_000 and "set_animation" not in capsys.readouterr().err
    assert main(["animate", "--torque", "3", "--out", str(tmp_path)]) == 2
    assert "--torque: sizes the disturbance; expected it with --experiment disturbance only" in capsys.readouterr().err
    assert main(["animate", "--experiment", "disturbance", "--torque", "nan", "--out", str(tmp_path)]) == 2
    assert "--torque: expected a finite number, got nan" in capsys.readouterr().err
    assert main(["animate", "--input", "4", "--out", str(tmp_path)]) == 2
    assert "--input: expected 1, 2 or 3, got 4" in capsys.readouterr().err
    assert main(["animate", "--duration", "1e6", "--out", str(tmp_path)]) == 2
    assert "--duration: expected at most 600 s (the page holds every frame), got 1000000.0" in capsys.readouterr().err
    assert main(["animate", "--duration", "0", "--out", str(tmp_path)]) == 2
    assert "--duration: expected a time > 0 s, got 0.0" in capsys.readouterr().err
    assert np.isfinite(page.stat().st_size)


@pytest.fixture(scope="module")
def tracking_animation():
    return record_animation(load_scenario(), "tracking", design="computed_torque")


def test_the_tracking_animation_plays_the_trajectory_and_its_hold(tracking_animation):
    s = load_scenario()
    duration = s.trajectory.duration_s * (len(s.trajectory.waypoints_rad) - 1) + s.trajectory.hold_s
    assert tracking_animation.frames == round(duration * FRAME_RATE) + 1


@pytest.mark.slow
def test_headless_chromium_shows_the_desired_path_the_framed_arm_and_the_open_controls(tracking_animation, tmp_path,
                                                                                       chromium):
    page = tmp_path / "tracking.html"
    page.write_text(tracking_animation.html, encoding="utf-8")
    console = chromium.render(page, tmp_path / "tracking.png", webgl=True)
    assert _js_errors(console) == [], console
    import matplotlib.image

    img = matplotlib.image.imread(tmp_path / "tracking.png")[..., :3]
    view = img[:, :555]  # left of the opened controls (dat.GUI's 245 px of the 800 px window)
    blue = (view[..., 2] > view[..., 0] + 0.25) & (view[..., 2] > 0.5)
    green = (view[..., 1] > view[..., 0] + 0.25) & (view[..., 1] > view[..., 2] + 0.15)
    red = (view[..., 0] > 0.5) & (view[..., 0] > view[..., 2] + 0.3) & (view[..., 1] < 0.3)
    assert blue.sum() > 1500 and green.sum() > 40 and red.sum() > 20, (blue.sum(), green.sum(), red.sum())
    cols = np.nonzero(blue.any(axis=0) | green.any(axis=0))[0]
    rows = np.nonzero(blue.any(axis=1) | green.any(axis=1))[0]
    # framed: the arm and its path span most of the free view, and none of it runs off its edges
    assert np.ptp(cols) > 0.6 * view.shape[1] and np.ptp(rows) > 0.3 * view.shape[0], (np.ptp(cols), np.ptp(rows))
    assert cols.min() > 5 and cols.max() < view.shape[1] - 5 and rows.min() > 5 and rows.max() < view.shape[0] - 5
    dom = chromium.run(tmp_path / "tracking_dom.profile", "--dump-dom", f"file://{page}",
                     webgl=True).stdout
    assert ">Close Controls<" in dom and ">desired_path<" in dom


def test_the_tracking_animation_refuses_step_options_and_unknown_designs(tmp_path, capsys):
    assert main(["animate", "--experiment", "tracking", "--amplitude", "0.2", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == ("arm-drake: error: --amplitude: sets the reference step; the tracking "
                                               "animation follows the scenario's trajectory (expected it with "
                                               "--experiment step only)")
    assert main(["animate", "--experiment", "tracking", "--design", "nope", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip().startswith("arm-drake: error: --design: expected one of pole_placement, ")
    assert not list(tmp_path.iterdir())
