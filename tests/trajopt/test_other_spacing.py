"""A column whose tray spacing the library does not support is refused by ``make library``'s
build, naming the spacing and the range, before anything is solved or written.

20 in is below the range: the transitions built and verified there (session 8), but the
walker's stance, the arm folded forward, stands 0.516 m tall and its wheel would touch a
tray 0.508 m above (``tests/trajopt/intermediate``: the stowed robot against the tray
above)."""

from __future__ import annotations

from models.column import DEFAULT_COLUMN_FILE
from trajopt.__main__ import main as trajopt_main


def test_a_20_in_column_is_refused_naming_the_spacing_and_the_range(tmp_path, capsys):
    text = DEFAULT_COLUMN_FILE.read_text()
    assert 'tray_spacing = "22 in"' in text
    column_file = tmp_path / "column.toml"
    column_file.write_text(text.replace('tray_spacing = "22 in"', 'tray_spacing = "20 in"'))
    out = tmp_path / "library"
    code = trajopt_main(["build", "--column", str(column_file), "--out", str(out)])
    assert code == 2
    error = capsys.readouterr().err
    assert "tray spacing 20.0 in (0.508 m) is outside the supported range 22-26 in" in error
    assert not list(out.glob("*.npz"))
