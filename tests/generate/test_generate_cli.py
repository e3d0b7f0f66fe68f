"""``mpcshare generate``: the scenes of generate_scenes, as files that run; bad input exits 2."""

from __future__ import annotations

import pytest

from mpcshare.cli import main
from mpcshare.generate import FieldParams, generate_scenes, laser_only_ids
from mpcshare.scenario import load_scenario


def test_writes_the_same_scenes_as_the_api(tmp_path, capsys):
    assert main(["generate", "field", "--seed", "5", "--count", "2", "--driver", "straight",
                 "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert len(printed) == 2 and "straight driver" in printed[0]
    api = generate_scenes("field", 2, seed=5, params=FieldParams(driver="straight"))
    for i, sc in enumerate(api):
        back = load_scenario(tmp_path / f"field-5-{i}.toml")
        assert back.model_dump() == sc.model_dump()
        human = load_scenario(tmp_path / f"field-5-{i}-human-world.toml")
        assert not laser_only_ids(human)


def test_a_written_scene_runs(tmp_path):
    assert main(["generate", "corridor", "--seed", "1", "--shape", "L", "--out",
                 str(tmp_path)]) == 0
    assert main(["run", str(tmp_path / "corridor-1-0.toml"), "--mode", "human", "--set",
                 "sim.t_max=5.0", "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "summary.json").is_file()


@pytest.mark.parametrize(("args", "key"), [
    (["field", "--count", "0"], "--count"),
    (["field", "--shape", "L"], "--shape"),
    (["field", "--tremor", "2"], "--tremor"),
    (["maze"], "generate"),
])
def test_bad_arguments_are_one_error_line(tmp_path, capsys, args, key):
    assert main(["generate", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: argument: ") and key in err[0]


def test_out_must_be_a_folder(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("")
    assert main(["generate", "field", "--out", str(f)]) == 2
    assert capsys.readouterr().err.startswith(f"error: {f}: --out: not a folder")
