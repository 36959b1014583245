"""``cspr robot show`` and ``cspr robot import``, run in-process."""

import pathlib

import pytest

import cspr
from cspr import cli

DATA = pathlib.Path(__file__).resolve().parents[2] / "crates" / "cspr-core" / "data"
BODIES = DATA / "caspr" / "IPAnema_1_bodies.xml"
CABLES = DATA / "caspr" / "IPAnema_1_cables.xml"
WIREX = DATA / "wirex" / "IPAnema.wcrfx"


def test_show_summarises_every_format(tmp_path, capsys):
    paper = tmp_path / "paper.toml"
    paper.write_text(cspr.Robot.paper().to_toml())
    point4 = tmp_path / "point4.json"
    point4.write_text(cspr.CableRobot.builtin("point4").to_json())
    cases = [
        ([str(BODIES)], "kind:        spatial", "cables:      8"),
        ([str(CABLES), str(BODIES)], "redundancy:  2", "mass:        25 kg"),
        ([str(WIREX)], "name:        IPAnema", "winches:     8"),
        ([str(paper)], "winches:     4", "DOF:         6"),
        ([str(point4)], "kind:        point", "redundancy:  1"),
    ]
    for files, *expected in cases:
        assert cli.main(["robot", "show", *files]) == 0
        out = capsys.readouterr().out
        for line in expected:
            assert line in out, out
        assert "home lengths (m)" in out


def test_show_names_a_cable_set_and_refuses_unknown_ones(capsys):
    xz = DATA / "caspr" / "Example_point_XZ_bodies.xml"
    assert cli.main(["robot", "show", str(xz), "--cable-set", "4_cables"]) == 0
    assert "cables:      4" in capsys.readouterr().out
    assert cli.main(["robot", "show", str(xz), "--cable-set", "nine"]) == 1
    assert "3_cables" in capsys.readouterr().err


def test_import_writes_and_never_overwrites_without_force(tmp_path, capsys):
    out = tmp_path / "robot.toml"
    assert cli.main(["robot", "import", str(BODIES), str(CABLES), "--out", str(out)]) == 0
    assert cspr.CableRobot.from_file(out) == cspr.CableRobot.from_caspr(BODIES, CABLES)
    out.write_text("# mine\n")
    assert cli.main(["robot", "import", str(WIREX), "--out", str(out)]) == 1
    assert "--force" in capsys.readouterr().err
    assert out.read_text() == "# mine\n"
    assert cli.main(["robot", "import", str(WIREX), "--out", str(out), "--force"]) == 0
    assert cspr.CableRobot.from_file(out) == cspr.CableRobot.from_wirex(WIREX)
    js = tmp_path / "robot.json"
    assert cli.main(["robot", "import", str(WIREX), "--out", str(js)]) == 0
    assert cspr.CableRobot.from_file(js) == cspr.CableRobot.from_wirex(WIREX)


def test_import_refuses_what_it_cannot_read(tmp_path, capsys):
    bad = tmp_path / "cut.wcrfx"
    bad.write_text(WIREX.read_text()[:1000])
    assert cli.main(["robot", "import", str(bad), "--out", str(tmp_path / "r.toml")]) == 1
    assert "malformed XML" in capsys.readouterr().err
    assert not (tmp_path / "r.toml").exists()
    other = tmp_path / "scene.xml"
    other.write_text("<mujoco/>")
    assert cli.main(["robot", "show", str(other)]) == 1
    assert "neither a CASPR nor a WireX" in capsys.readouterr().err


@pytest.mark.parametrize("args", [["robot"], ["robot", "--json"]])
def test_the_plain_robot_command_still_prints_the_paper_robot(args, capsys):
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    expected = cspr.Robot.paper().to_json() if "--json" in args else cspr.Robot.paper().to_toml()
    assert out.strip() == expected.strip()
