"""Another supported tray spacing end to end: the library built for a column 24 in apart
(the default is 22 in) and verified in MuJoCo through the two commands ``make library
COLUMN=FILE`` runs. *down* is solved by continuation from the committed 22 in library
(:mod:`trajopt.continuation`), *up* from it reversed; every entry (both transitions and
the four intermediate motions) must pass verify at every tray.

One build (about 2 minutes of one core) and twelve physics episodes, once for the module.
"""

from __future__ import annotations

import pytest

from library import verdicts
from models import INCH
from models.column import DEFAULT_COLUMN_FILE, load_column
from player.__main__ import main as player_main
from trajopt.__main__ import main as trajopt_main

pytestmark = [pytest.mark.slow, pytest.mark.longest]
SPACING = 24.0  # [in]
ENTRIES = ("down", "post_down", "post_up", "pre_down", "pre_up", "up")
TRANSITIONS = ("down", "up")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("spacing")
    text = DEFAULT_COLUMN_FILE.read_text()
    assert 'tray_spacing = "22 in"' in text
    column_file = folder / "column.toml"
    column_file.write_text(
        text.replace('tray_spacing = "22 in"', f'tray_spacing = "{SPACING:.0f} in"')
    )
    library_dir = folder / "library"
    build_code = trajopt_main(["build", "--column", str(column_file), "--out", str(library_dir)])
    verify_code = player_main(
        ["verify", "--column", str(column_file), "--library", str(library_dir)]
    )
    return load_column(column_file), library_dir, build_code, verify_code


def test_both_transitions_and_their_intermediate_motions_are_built(built):
    column, library_dir, build_code, _ = built
    assert column.tray_spacing == pytest.approx(SPACING * INCH)
    assert build_code == 0
    assert sorted(p.stem for p in library_dir.glob("*.npz")) == list(ENTRIES)


def test_both_transitions_pass_verify_at_every_tray(built):
    _, library_dir, _, _ = built
    recorded = [v for v in verdicts.read(library_dir) if v.entry in TRANSITIONS]
    assert sorted((v.entry, v.tray) for v in recorded) == [
        (e, t) for e in TRANSITIONS for t in (0, 1)
    ]
    assert [v.failed for v in recorded if not v.passed] == []
    assert all(v.geometry["tray_spacing"] == pytest.approx(SPACING * INCH) for v in recorded)


def test_every_entry_passes_verify_at_every_tray(built):
    _, library_dir, _, verify_code = built
    recorded = verdicts.read(library_dir)
    assert sorted((v.entry, v.tray) for v in recorded) == [(e, t) for e in ENTRIES for t in (0, 1)]
    assert [v.failed for v in recorded if not v.passed] == []
    assert verify_code == 0
