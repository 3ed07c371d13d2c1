"""render_movie.py --live: the options it refuses, before any work (the page itself: tests/web/test_live.py)."""

import pytest

from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline.cli import UsageError


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--out", "x.mp4"], "must be an .html file"),
        (["--out", "frames"], "must be an .html file"),
        (["--out", "x.html", "--frames", "1:2"], "do not apply"),
        (["--out", "x.html", "--save-blend", "x.blend"], "do not apply"),
    ],
)
def test_live_refuses_what_it_cannot_write(tmp_path, extra, message):
    extra = [str(tmp_path / part) if part in ("x.mp4", "frames", "x.html", "x.blend") else part for part in extra]
    with pytest.raises(UsageError, match=message):
        render_movie.parse_arguments(["--live", *extra])
    assert list(tmp_path.iterdir()) == []


def test_live_takes_an_html_out(tmp_path):
    args = render_movie.parse_arguments(["--live", "--program", "i j", "--out", str(tmp_path / "qd.html")])
    assert args.live and args.form == "html"


def test_markup_in_the_live_pages_data_reads_back_as_written():
    """A program or caption holding markup ends no script element and switches the HTML parser
    into no other state: the data script holds no '<' at all, and decodes to the data as given."""
    from qd_addon.exports import live_page

    data = {"program": 'i "<!--<script>" k', "captions": ["</script><b>&amp;"]}
    html = live_page.page(data, "a <title> & more")
    script = html.split('id="qd-live">', 1)[1].split("</script>", 1)[0]
    assert "<" not in script and live_page.read_data(html) == data
    assert "<title>a &lt;title> &amp; more</title>" in html


@pytest.mark.parametrize(("extra", "angles"), [([], "radians"), (["--readout-angles", "degrees"], "degrees")])
def test_the_live_page_writes_the_readout_as_the_command_line_asks(tmp_path, extra, angles):
    """--readout-angles reaches the live page's data, which its readout follows (in the browser:
    tests/web/test_live.py)."""
    from qd_addon.exports import live_page

    out = tmp_path / "live.html"
    assert render_movie.main(["--live", "--program", "i", *extra, "--out", str(out)]) == 0
    assert live_page.read_data(out.read_text(encoding="utf-8"))["readout_angles"] == angles
