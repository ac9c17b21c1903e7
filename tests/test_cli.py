import subprocess
import sys

from linesim import __version__
from linesim.cli import main


def test_version(capsys):
    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out


def test_no_command_prints_help(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "figures" in out


def test_unknown_figure_is_an_error(capsys, tmp_path):
    assert main(["figures", "no-such-figure", "--out", str(tmp_path)]) == 2
    assert "no-such-figure" in capsys.readouterr().err


def test_module_entry_point():
    res = subprocess.run([sys.executable, "-m", "linesim", "--version"], capture_output=True,
                         text=True, check=True)
    assert "linesim" in res.stdout


def test_parser_imports_no_config_model():
    """The command line is built without the layout models (pydantic): ``linesim report``
    and ``--help`` do not pay for them; a number flag or --fidelity reads its range or
    choices from them when given (checked by the bad-flag cases)."""
    import subprocess
    import sys

    code = ("import sys, linesim.cli as c; p = c.build_parser(); "
            "a = p.parse_args(['report', 'somewhere']); "
            "print(sorted(m for m in sys.modules if m.startswith(('linesim.config', "
            "'pydantic'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
