"""The chapter-6 figures of linesim.control are registered and render to PNG."""

from linesim.figures import available, generate

NAMES = ["fig6_1", "fig6_2", "fig6_3", "fig6_6", "fig6_7", "fig6_8"]


def test_control_figures_render(tmp_path):
    assert set(NAMES) <= set(available())
    paths = generate(tmp_path, NAMES)
    assert [p.name for p in paths] == [f"{n}.png" for n in NAMES]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
