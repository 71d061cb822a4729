"""report.html in headless Chromium (Debian's chromium, installed by scripts/setup.sh): served from
localhost, the page loads, the video element plays, the top-down plot decodes; a screenshot is taken."""
from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

import scenesit
from cdp_chromium import check_report, find_chromium


@pytest.fixture(scope="module")
def run(room_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("html") / "run"
    return scenesit.populate_room(room_dir, out, humans=2, duration_s=1.5, size=(320, 240))


@pytest.mark.skipif(find_chromium() is None, reason="chromium missing: apt-get install chromium (scripts/setup.sh)")
def test_report_html_plays_the_video_and_shows_the_plot_in_chromium(run, tmp_path):
    shot = tmp_path / "report.png"
    state = check_report(run.out, shot)
    assert state["video"] == "playing", state
    assert float(state["videoTime"]) > 0.2
    assert state["plot"] == "loaded" and state["plot_size"][0] > 300
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape[0] > 800 and image.shape[1] >= 1000
    assert image.std() > 20  # a rendered page, not a blank one


def test_report_html_without_video_says_so(room_dir, tmp_path):
    report = scenesit.populate_room(room_dir, tmp_path / "run", humans=1, duration_s=0.5, video=False)
    page = (report.out / "report.html").read_text()
    assert "<video" not in page and "No video" in page and 'id="plot" src="plot.png"' in page
    assert json.loads((report.out / "report.json").read_text())["files"].get("video") is None
    if find_chromium() is not None:
        state = check_report(report.out)
        assert state["video"] == "none" and state["plot"] == "loaded"
