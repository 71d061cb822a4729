"""``report.html``: one self-contained page (no network) beside the files it shows.

It holds the video (``video.mp4``, muted, autoplay, looping), the top-down plot (``plot.png``),
the thumbnails, a table of the people and the run's figures. A small script marks the page for
automated checks: ``data-video`` on ``<body>`` becomes ``playing`` once the video has advanced,
``error`` if it cannot play, ``none`` without a video; ``data-plot`` becomes ``loaded`` when the
plot image has decoded.
"""
from __future__ import annotations

import html
from pathlib import Path

from scenesit.populate.report import PopulateReport

_STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1100px;color:#222}
h1{font-size:1.4em} h2{font-size:1.1em;margin-top:1.4em}
.row{display:flex;flex-wrap:wrap;gap:1em;align-items:flex-start}
video,img{max-width:100%;border:1px solid #ccc}
table{border-collapse:collapse;font-size:.9em} td,th{border:1px solid #ccc;padding:.25em .5em;text-align:right}
th{background:#f3f3f3} td.l{text-align:left} .ok{color:#18794e;font-weight:600} .no{color:#b42318}
.note{background:#fff8e1;border-left:4px solid #f0b400;padding:.5em .8em}
"""

_SCRIPT = """
(function(){
  var b=document.body, v=document.getElementById('video'), p=document.getElementById('plot');
  function plot(){ if(p.complete && p.naturalWidth>0){ b.dataset.plot='loaded'; } }
  p.addEventListener('load', plot); plot();
  if(!v){ b.dataset.video='none'; return; }
  b.dataset.video='waiting';
  v.addEventListener('timeupdate', function(){ if(v.currentTime>0.2){ b.dataset.video='playing';
    b.dataset.videoTime=v.currentTime.toFixed(2); } });
  v.addEventListener('error', function(){ b.dataset.video='error'; }, true);
  var s=v.play(); if(s && s.catch){ s.catch(function(e){ b.dataset.videoPlayError=String(e); }); }
})();
"""


def write_html(report: PopulateReport, folder: Path, *, video: str | None, plot: str,
               thumbnails: list[str]) -> str:
    """Write ``folder/report.html``; returns its name.

    Args:
        report: the run's report (its files and figures).
        folder: the output folder (paths below are relative to it).
        video: the mp4, or None (``--no-video``).
        plot: the top-down PNG.
        thumbnails: still PNGs to show.
    """
    e = html.escape
    rows = []
    for p in report.people:
        state = '<span class="ok">seated</span>' if p.success else '<span class="no">not seated</span>'
        rows.append(
            f"<tr><td class=l>{e(p.label)}</td><td>{p.seat} ({e(p.seat_kind)})</td>"
            f"<td>{p.start[0]:.2f}, {p.start[1]:.2f}</td><td>{state}</td>"
            f"<td>{'-' if p.time_to_sit is None else f'{p.time_to_sit:.2f}'}</td><td>{p.min_dist:.3f}</td>"
            f"<td>{p.path_m:.2f}</td><td>{p.departed_at:.1f}</td><td>{p.waited_s:.1f}</td>"
            f"<td class=l>{e(' > '.join(p.subtasks))}</td></tr>")
    timings = "".join(f"<tr><td class=l>{e(k)}</td><td>{v:.2f}</td></tr>" for k, v in report.timings_s.items())
    sim = "".join(f"<tr><td class=l>{e(k)}</td><td>{e(str(v))}</td></tr>" for k, v in report.sim.items())
    notes = "".join(f'<p class="note">{e(n)}</p>' for n in report.notes)
    media = (f'<video id="video" src="{e(video)}" controls muted autoplay loop playsinline width="640"></video>'
             if video else "<p>No video (run without <code>--no-video</code> to render one).</p>")
    stills = "".join(f'<img src="{e(t)}" alt="{e(t)}" width="320">' for t in thumbnails)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>scenesit populate-room: {e(Path(report.input).name)}</title>
<style>{_STYLE}</style></head>
<body>
<h1>populate-room: {e(report.input)}</h1>
<p><b>{report.seated} of {len(report.people)}</b> people seated ({100 * report.success_rate:.0f} %),
{report.seats_found} seats found, controller <code>{e(report.controller)}</code>, seed {report.seed},
{report.duration_s:.1f} s simulated.</p>
{notes}
<div class="row">{media}
<img id="plot" src="{e(plot)}" alt="top-down plot of the room" width="420"></div>
<h2>People</h2>
<table><tr><th>person</th><th>seat</th><th>start x, y (m)</th><th>outcome</th><th>time to sit (s)</th>
<th>min dist (m)</th><th>path (m)</th><th>set off (s)</th><th>waited (s)</th><th>subtasks</th></tr>
{''.join(rows)}</table>
<h2>Stills</h2><div class="row">{stills}</div>
<h2>Figures</h2><div class="row">
<table><tr><th>stage</th><th>wall s</th></tr>{timings}</table>
<table><tr><th>simulation</th><th>value</th></tr>{sim}</table></div>
<script>{_SCRIPT}</script>
</body></html>
"""
    (folder / "report.html").write_text(page)
    return "report.html"
