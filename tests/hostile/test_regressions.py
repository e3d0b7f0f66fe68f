"""One named regression test per defect of issue 15 (and its minor ones).

Each reproduces the defect as the issue describes it and checks the contract: exit 2 with one
``error: FILE: KEY: message`` line (or a documented outcome), nothing written that should not
be, nothing lost. Cases that would exhaust memory or hang on a broken build run bounded in
memory and time (``cli.capped``, :func:`conftest.capped`); the ones that need processes (two
sweeps at once, a dead claimant) start them.
"""

from __future__ import annotations

import os
import sqlite3
import stat
import struct
import subprocess
import sys
import textwrap
import time
import zlib
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # drive without a window
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from mpcshare.scenario import builtin_scenarios  # noqa: E402

OBSTACLES = builtin_scenarios()["paper-obstacles"].read_text(encoding="utf-8")
SHORT = ["--set", "sim.t_max=0.3"]


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


# -- 2. the laser's field of view -----------------------------------------------------------

@pytest.mark.parametrize("override, key", [
    (["laser.angle_min=-1e6"], "laser.angle_min"),
    (["laser.angle_min=-1e4"], "laser.angle_min"),
    (["laser.angle_min=1", "laser.angle_max=-1"], "laser.angle_max"),
    (["laser.angle_min=-4", "laser.angle_max=4"], "laser.angle_max"),
])
def test_defect_02_laser_field_of_view_is_bounded_and_ordered(cli, tmp_path, override, key):
    sets = [a for o in override for a in ("--set", o)]
    r = cli.capped(["run", "paper-obstacles", *SHORT, *sets, "--out", tmp_path / "o"])
    assert r.rc == 2, r.err
    assert r.error_line().startswith(f"error: --set: {key}: "), r.err
    assert not (tmp_path / "o").exists()


# -- 3. a decompression bomb as a map image -------------------------------------------------

def _png_header_only(width: int, height: int) -> bytes:
    """A PNG that claims width x height grey pixels (one tiny IDAT: a bomb's header)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + chunk(b"IEND", b""))


def test_defect_03_png_decompression_bomb_is_one_error_line(cli, tmp_path):
    (tmp_path / "bomb.png").write_bytes(_png_header_only(14000, 14000))
    (tmp_path / "bomb.yaml").write_text("image: bomb.png\nresolution: 0.05\n"
                                        "origin: [0.0, 0.0, 0.0]\noccupied_thresh: 0.65\n"
                                        "free_thresh: 0.196\nnegate: 0\n")
    sc = tmp_path / "sc.toml"
    sc.write_text(OBSTACLES + '\n[[obstacles]]\nid = "M"\ntype = "map"\nyaml = "bomb.yaml"\n')
    r = cli.capped(["run", sc, *SHORT, "--out", tmp_path / "o"])
    assert r.rc == 2, r.err
    line = r.error_line()
    assert line.startswith(f"error: {tmp_path / 'bomb.yaml'}: image: "), line
    assert "pixels" in line


# -- 4. sweep sizes --------------------------------------------------------------------------

@pytest.mark.parametrize("body, key", [
    ("seeds = 10000000000\n", "seeds"),
    ('[random]\n"mediator.C" = { low = 0.1, high = 1.0, n = 1000000000000 }\n', "max_trials"),
    ("[grid]\n" + "".join(f'"{k}" = [{", ".join(str(0.1 * (i + 1)) for i in range(10))}]\n'
                          for k in ("mediator.C", "mediator.P0", "human.speed",
                                    "sim.goal_tolerance", "human.lookahead",
                                    "human.waypoint_tolerance", "human.stop_tolerance")),
     "max_trials"),
], ids=["10^10 seeds", "10^12 random samples", "10^7 grid cells"])
def test_defect_04_sweep_size_is_counted_first_and_refused_above_the_limit(
    cli, tmp_path, body, key
):
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\nmodes = ["human"]\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n' + body)
    r = cli.capped(["sweep", spec, "--store", tmp_path / "s.sqlite", "--workers", "0"])
    assert r.rc == 2, r.err
    line = r.error_line()
    assert line.startswith(f"error: {spec}: {key}: "), line
    assert "limit" in line and "max_trials" in line
    assert not (tmp_path / "s.sqlite").exists()


def test_defect_04_max_trials_raises_the_limit_and_pairs_are_validated(cli, tmp_path):
    from mpcshare.errors import InputError
    from mpcshare.sweep import load_spec

    text = ('scenario = "paper-doorway"\nmodes = ["human"]\nseeds = 2\nmax_trials = 4\n'
            'trial = "mpcshare.sweep.testing:fake_trial"\n'
            '[grid]\n"platform.length" = [0.65, 0.4]\n"platform.wheel_base" = [0.45]\n')
    with pytest.raises(InputError) as e:  # 0.4 m long with a 0.45 m wheel base: a pair clash
        load_spec(_spec(tmp_path, text))
    assert "wheel_base" in str(e.value)
    ok = load_spec(_spec(tmp_path, text.replace("0.4]", "0.5]").replace("0.45]", "0.45, 0.3]")
                         .replace("max_trials = 4", "max_trials = 8")))
    assert ok.n_trials() == 8
    with pytest.raises(InputError) as e:
        load_spec(_spec(tmp_path, text.replace("0.4]", "0.5]").replace("0.45]", "0.45, 0.3]")))
    assert e.value.key == "max_trials"


# -- 5. two sweeps on one store --------------------------------------------------------------

def test_defect_05_two_stores_open_at_once_add_the_same_new_column(cli, tmp_path):
    from mpcshare.sweep import Store, load_spec, provenance

    spec = _spec(tmp_path, 'scenario = "paper-doorway"\nmodes = ["human"]\nseeds = 2\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    sweep = load_spec(spec)
    t0, t1 = sweep.trials()
    db = tmp_path / "s.sqlite"
    a, b = Store(db), Store(db)  # both cache the columns now
    try:
        for store, trial in ((a, t0), (b, t1)):
            store.add_spec(sweep, [t0, t1])
            store.record(trial, sweep, provenance(),
                         summary={"termination": "collision", "a_new_key": "front"})
        assert {r["a_new_key"] for r in a.rows()} == {"front"}
    finally:
        a.close()
        b.close()


def test_defect_05_two_sweeps_on_one_store_run_each_trial_once(cli, tmp_path):
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\nmodes = ["human"]\nseeds = 12\n'
                 'trial = "mpcshare.sweep.testing:sleepy_trial"\n')
    db = tmp_path / "s.sqlite"
    cmd = [sys.executable, "-m", "mpcshare", "sweep", str(spec), "--store", str(db),
           "--workers", "0"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)]
    time.sleep(0.2)
    procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True))
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
        assert "Traceback" not in err
    ran = [int(out.split(" run,")[0].rsplit(" ", 1)[1]) for out, _ in outs]
    assert sum(ran) == 12, outs  # each trial once, whichever sweep took it
    con = sqlite3.connect(db)
    try:
        assert con.execute("SELECT count(*) FROM trials WHERE status = 'ok'").fetchone() == (12,)
        assert con.execute("SELECT count(*) FROM claims").fetchone() == (0,)
    finally:
        con.close()


def test_defect_05_a_claim_of_a_dead_sweep_is_taken_over(cli, tmp_path):
    from mpcshare.sweep import Store, load_spec

    spec = _spec(tmp_path, 'scenario = "paper-doorway"\nmodes = ["human"]\nseeds = 3\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    db = tmp_path / "s.sqlite"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    import socket

    with Store(db) as store:
        sweep = load_spec(spec)
        with store.transaction() as c:
            for t in sweep.trials():
                c.execute("INSERT INTO claims VALUES (?, ?, ?)",
                          (t.key, f"{socket.gethostname()}:{dead}:x", "then"))
    r = cli.call(["sweep", spec, "--store", db, "--workers", "0"])
    assert r.rc == 0, r.err
    assert "3 run" in r.out


# -- 6. a corrupt store ---------------------------------------------------------------------

def _filled_store(cli, tmp_path: Path) -> tuple[Path, Path]:
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\nmodes = ["human", "anm"]\nseeds = 48\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    db = tmp_path / "s.sqlite"
    assert cli.call(["sweep", spec, "--store", db, "--workers", "0"]).rc == 0
    return spec, db


@pytest.mark.parametrize("offset", [100, 4096, 8192, 12000, 20000, 40000])
def test_defect_06_a_corrupt_store_is_refused_never_skipped(cli, tmp_path, offset):
    spec, db = _filled_store(cli, tmp_path)
    with open(db, "r+b") as f:
        f.seek(offset)
        f.write(b"\xa5" * 1024)
    con = sqlite3.connect(db)
    try:
        con.execute("PRAGMA integrity_check").fetchall()
        healthy = con.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
    except sqlite3.DatabaseError:
        healthy = False
    finally:
        con.close()
    assert not healthy  # these offsets hit live pages
    for argv in (["sweep", spec, "--store", db, "--workers", "0"],
                 ["sweep", "export", db, "--csv", tmp_path / "x.csv"]):
        r = cli.call(argv)
        assert r.rc == 2, (argv, r.out, r.err)
        line = r.error_line()
        assert line.startswith(f"error: {db}: (store): "), line
        assert "skipped" not in r.out + r.err
    assert not (tmp_path / "x.csv").exists()


# -- 8. export is read-only -----------------------------------------------------------------

@pytest.mark.parametrize("kind", ["empty file", "foreign SQLite"])
def test_defect_08_export_never_writes_into_the_file_it_reads(cli, tmp_path, kind):
    db = tmp_path / "x.sqlite"
    if kind == "empty file":
        db.write_bytes(b"")
    else:
        con = sqlite3.connect(db)
        con.execute("CREATE TABLE mine (a)")
        con.commit()
        con.close()
    before = db.read_bytes()
    r = cli.call(["sweep", "export", db])
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {db}: (store): not a sweep store")
    assert db.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.sqlite"]


def test_defect_08_export_reads_a_store_in_a_read_only_folder(cli, tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders; the read-only open is checked above")
    spec, db = _filled_store(cli, tmp_path)
    os.chmod(tmp_path, 0o555)
    try:
        r = cli.call(["sweep", "export", db])
        assert r.rc == 0, r.err
    finally:
        os.chmod(tmp_path, 0o755)


# -- 9. strict types ------------------------------------------------------------------------

@pytest.mark.parametrize("override, key", [
    ("sim.t_max=true", "sim.t_max"),
    ('sim.t_max="5"', "sim.t_max"),
    ('safety.protective_stop="yes"', "safety.protective_stop"),
    ("controller.substeps=2.0", "controller.substeps"),
    ("start=[0,0,true]", "start.2"),
    ("sim.t_max=1979-05-27", "sim.t_max"),
])
def test_defect_09_wrong_types_are_refused_not_coerced(cli, tmp_path, override, key):
    r = cli.run("paper-obstacles", *SHORT, "--set", override, "--out", tmp_path / "o")
    assert r.rc == 2, r.err
    assert r.error_line().startswith(f"error: --set: {key}: "), r.err


def test_defect_09_strict_types_in_a_scenario_file(cli, tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(OBSTACLES.replace("T = 0.1 ", 'T = "0.1" ', 1))
    r = cli.run(sc, "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {sc}: sim.T: ")


def test_defect_09_an_integer_where_a_float_is_meant_is_accepted(cli, tmp_path):
    r = cli.run("paper-obstacles", "--set", "sim.t_max=1", "--set", "mediator.C=1",
            "--out", tmp_path / "o")
    assert r.rc == 0, r.err


def test_defect_09_every_builtin_scenario_validates_strictly(cli):
    import tomllib

    from mpcshare.scenario import Scenario, validate_scenario

    for name, path in builtin_scenarios().items():
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
        assert validate_scenario(doc) == Scenario.model_validate(doc), name


# -- 10. obstacle id versus index -----------------------------------------------------------

def test_defect_10_an_id_that_is_a_number_is_refused(cli, tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(OBSTACLES.replace('id = "B"', 'id = "1"').replace('id = "C"', 'id = "0"'))
    r = cli.run(sc, *SHORT, "--set", "obstacles.0.radius=0.5", "--out", tmp_path / "o")
    assert r.rc == 2
    line = r.error_line()
    assert line.startswith(f"error: {sc}: obstacles.") and ".id: " in line, line


def test_defect_10_two_spec_keys_for_one_field_are_refused(cli, tmp_path):
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\nmodes = ["human"]\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n[grid]\n'
                 '"obstacles.door.width" = [0.7, 0.8]\n"obstacles.0.width" = [0.9]\n')
    r = cli.call(["sweep", spec, "--store", tmp_path / "s.sqlite", "--workers", "0"])
    assert r.rc == 2
    line = r.error_line()
    assert line.startswith(f"error: {spec}: grid.obstacles.") and "same field" in line, line
    assert not (tmp_path / "s.sqlite").exists()


# -- 11. huge finite coordinates ------------------------------------------------------------

@pytest.mark.parametrize("text, key", [
    ('\n[[obstacles]]\nid = "Z"\ntype = "circle"\ncenter = [1e300, 0.0]\nradius = 1e300\n',
     "obstacles.3.center"),
    ('\n[[obstacles]]\nid = "Z"\ntype = "wall"\nstart = [0.0, 1e6]\nend = [1.0, 1e6]\n',
     "obstacles.3.start"),
])
def test_defect_11_huge_coordinates_are_refused(cli, tmp_path, text, key):
    sc = tmp_path / "s.toml"
    sc.write_text(OBSTACLES + text)
    r = cli.run(sc, *SHORT, "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {sc}: {key}"), r.err


@pytest.mark.parametrize("yaml_edit, key", [
    (("0.05", "1.0e+300"), "resolution"),
    (("[8.0, -1.0, 0.0]", "[1.0e+300, -1.0, 0.0]"), "origin"),
    (("0.05", "50.0"), "resolution"),  # 4 cells of 50 m from x = 8: fine; see below
])
def test_defect_11_huge_map_resolution_or_origin_is_refused(cli, tmp_path, yaml_edit, key):
    yaml_text = ("image: room.pgm\nresolution: 0.05\norigin: [8.0, -1.0, 0.0]\n"
                 "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n")
    yaml_text = yaml_text.replace(*yaml_edit)
    if key == "resolution" and yaml_edit[1] == "50.0":
        yaml_text = yaml_text.replace("[8.0,", "[99990.0,")
    (tmp_path / "room.yaml").write_text(yaml_text)
    (tmp_path / "room.pgm").write_bytes(b"P5\n4 3\n255\n" + bytes([0, 254, 254, 0] * 3))
    sc = tmp_path / "s.toml"
    sc.write_text(OBSTACLES + '\n[[obstacles]]\nid = "M"\ntype = "map"\nyaml = "room.yaml"\n')
    r = cli.run(sc, *SHORT, "--out", tmp_path / "o")
    assert r.rc == 2, r.err
    assert r.error_line().startswith(f"error: {tmp_path / 'room.yaml'}: {key}: "), r.err


# -- minor ones -----------------------------------------------------------------------------

def test_minor_nan_is_said_to_be_not_finite_not_out_of_range(cli, tmp_path):
    r = cli.run("paper-obstacles", "--set", "sim.T=nan", "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line() == "error: --set: sim.T: must be a finite number, got nan"


def test_minor_a_fault_of_a_scenario_without_faults(cli, tmp_path):
    r = cli.run("paper-obstacles", "--set", "faults.0.kind=scan_stale", "--out", tmp_path / "o")
    assert r.rc == 2
    line = r.error_line()
    assert line.startswith("error: --set: faults.0: ") and "0 faults" in line, line


@pytest.mark.parametrize("text, key", [
    ("vertices = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]", "vertices"),
    ("vertices = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]", "vertices"),
], ids=["bow-tie", "zero area"])
def test_minor_degenerate_polygons_are_refused(cli, tmp_path, text, key):
    sc = tmp_path / "s.toml"
    sc.write_text(OBSTACLES + f'\n[[obstacles]]\nid = "Z"\ntype = "polygon"\n{text}\n')
    r = cli.run(sc, *SHORT, "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {sc}: obstacles.3.{key}: "), r.err


def test_minor_zero_length_wall_is_refused(cli, tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(OBSTACLES + '\n[[obstacles]]\nid = "Z"\ntype = "wall"\n'
                  "start = [1.0, 1.0]\nend = [1.0, 1.0]\n")
    r = cli.run(sc, *SHORT, "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {sc}: obstacles.3.end: "), r.err


def test_minor_trial_names_only_functions_of_the_package(cli, tmp_path):
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\ntrial = "os:system"\n')
    r = cli.call(["sweep", spec, "--store", tmp_path / "s.sqlite", "--workers", "0"])
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {spec}: trial: ")


def test_minor_control_characters_are_not_echoed_raw(cli, tmp_path):
    r = cli.run("paper-obstacles", "--set", 'obstacles.C.id="a\\u001b[31mb"', "--out",
            tmp_path / "o")
    assert r.rc == 2
    line = r.error_line()
    assert "\x1b" not in line and "\\x1b" in line, line


def test_minor_yaml_1_2_numbers_in_a_map_file(cli, tmp_path):
    (tmp_path / "room.yaml").write_text("image: room.pgm\nresolution: 5e-2\n"
                                        "origin: [8.0, -1.0, 0.0]\noccupied_thresh: 0.65\n"
                                        "free_thresh: 1.96E-1\nnegate: 0\n")
    (tmp_path / "room.pgm").write_bytes(b"P5\n4 3\n255\n" + bytes([0, 254, 254, 0] * 3))
    sc = tmp_path / "s.toml"
    sc.write_text(OBSTACLES + '\n[[obstacles]]\nid = "M"\ntype = "map"\nyaml = "room.yaml"\n')
    r = cli.run(sc, *SHORT, "--out", tmp_path / "o")
    assert r.rc == 0, r.err


def test_minor_t_max_has_an_upper_bound(cli, tmp_path):
    r = cli.run("paper-obstacles", "--set", "sim.t_max=1e7", "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith("error: --set: sim.t_max: ")


def test_minor_exported_csv_follows_the_umask(cli, tmp_path):
    spec, db = _filled_store(cli, tmp_path)
    old = os.umask(0o022)
    try:
        assert cli.call(["sweep", "export", db, "--csv", tmp_path / "x.csv"]).rc == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "x.csv").stat().st_mode) == 0o644


# -- 1. --horizon --------------------------------------------------------------------------

@pytest.mark.parametrize("argv", [
    ["run", "paper-obstacles", "--horizon", "100000", "--out", "{out}"],
    ["run", "paper-obstacles", "--horizon", "501", "--out", "{out}"],
    ["drive", "paper-obstacles", "--horizon", "100000", "--keyboard", "--steps", "1"],
], ids=["run 100000", "run 501", "drive 100000"])
def test_defect_01_horizon_has_the_bound_of_sequencer_horizon(cli, tmp_path, argv):
    argv = [a.replace("{out}", str(tmp_path / "o")) for a in argv]
    r = cli.capped(argv)
    assert r.rc == 2, r.err
    assert r.error_line().startswith("error: argument: --horizon: "), r.err
    assert not (tmp_path / "o").exists()


# -- 7. write failures outside run's outputs ----------------------------------------------

def test_defect_07_figures_out_a_file_is_refused_before_any_run(cli, tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    r = cli.call(["figures", "--quick", "--only", "fig6", "--out", f])
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {f}: --out: "), r.err
    assert r.out == "" and f.read_text() == "x"


@pytest.mark.parametrize("target", ["a-folder", "missing/x.json", "a-file/x.json"])
def test_defect_07_bench_json_target_is_checked_before_the_bench(cli, tmp_path, target):
    (tmp_path / "a-folder").mkdir()
    (tmp_path / "a-file").write_text("x")
    r = cli.call(["bench", "--quick", "--only", "world", "--json", tmp_path / target])
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {tmp_path / target}: --json: "), r.err
    assert r.out == ""  # no bench ran


def test_defect_07_sweep_store_below_a_file(cli, tmp_path):
    (tmp_path / "a-file").write_text("x")
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    r = cli.call(["sweep", spec, "--store", tmp_path / "a-file" / "s.sqlite", "--workers", "0"])
    assert r.rc == 2
    assert ": --store: " in r.error_line(), r.err


def test_minor_csv_is_checked_before_the_sweep_runs(cli, tmp_path):
    (tmp_path / "a-folder").mkdir()
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    db = tmp_path / "s.sqlite"
    r = cli.call(["sweep", spec, "--store", db, "--workers", "0", "--csv", tmp_path / "a-folder"])
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {tmp_path / 'a-folder'}: --csv: "), r.err
    assert not db.exists()


@pytest.fixture
def full_disk(tmp_path):
    """A full tmpfs (root only), unmounted afterwards."""
    if os.geteuid() != 0:
        pytest.skip("a full disk is a tiny tmpfs, which needs root to mount")
    d = tmp_path / "full"
    d.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(d)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {p.stderr.strip()}")
    try:
        fd = os.open(d / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
        try:
            for chunk in (4096, 1):
                try:
                    while True:
                        os.write(fd, b"\0" * chunk)
                except OSError:
                    pass
        finally:
            os.close(fd)
        yield d
    finally:
        subprocess.run(["umount", "-l", str(d)], capture_output=True)


def test_defect_07_run_animate_on_a_full_disk(cli, full_disk):
    # The trace and summary are small; leave room for them only, not for the GIF.
    os.unlink(full_disk / "filler")
    with open(full_disk / "filler", "wb") as f:
        f.write(b"\0" * (64 * 1024 - 12 * 1024))
    r = cli.call(["run", "paper-obstacles", "--set", "sim.t_max=1.0", "--animate",
                  "--out", full_disk / "o"])
    assert r.rc == 2, (r.out, r.err)
    assert ": --out: " in r.error_line()
    left = sorted(p.name for p in (full_disk / "o").iterdir()) if (full_disk / "o").exists() \
        else []
    assert "run.gif" not in left and not [n for n in left if n.startswith(".")], left


def test_defect_07_drive_record_on_a_full_disk_keeps_the_recording(cli, full_disk):
    target = full_disk / "s.jsonl"
    r = cli.call(["drive", "paper-obstacles", "--keyboard", "--steps", "3", "--record", target])
    assert r.rc == 2, r.err
    line = r.error_line()
    assert line.startswith(f"error: {target}: --record: ") and "saved to " in line, line
    spare = Path(line.rsplit("saved to ", 1)[1].rsplit(" instead", 1)[0])
    try:
        assert cli.call(["replay", spare, "--out", full_disk.parent / "r"]).rc == 0
    finally:
        spare.unlink(missing_ok=True)
    assert not target.exists()


def test_defect_07_sweep_export_csv_on_a_full_disk(cli, tmp_path, full_disk):
    spec, db = _filled_store(cli, tmp_path)
    r = cli.call(["sweep", "export", db, "--csv", full_disk / "x.csv"])
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {full_disk / 'x.csv'}: --csv: "), r.err
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_defect_07_sweep_store_on_a_full_disk(cli, tmp_path, full_disk):
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    r = cli.call(["sweep", spec, "--store", full_disk / "s.sqlite", "--workers", "0"])
    assert r.rc == 2
    assert r.error_line().startswith(f"error: {full_disk / 's.sqlite'}: (store): "), r.err
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


# -- 12. a recording with a map ------------------------------------------------------------

def test_defect_12_a_recording_with_a_map_replays_from_another_folder(cli, tmp_path):
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    (here / "room.yaml").write_text("image: room.pgm\nresolution: 0.05\n"
                                    "origin: [8.0, -1.0, 0.0]\noccupied_thresh: 0.65\n"
                                    "free_thresh: 0.196\nnegate: 0\n")
    (here / "room.pgm").write_bytes(b"P5\n4 3\n255\n" + bytes([0, 254, 254, 0] * 3))
    (here / "s.toml").write_text(OBSTACLES + '\n[[obstacles]]\nid = "M"\ntype = "map"\n'
                                 'yaml = "room.yaml"\n')
    rec = there / "s.jsonl"
    r = cli.call(["drive", here / "s.toml", "--keyboard", "--steps", "3", "--record", rec])
    assert r.rc == 0, r.err
    for f in here.iterdir():
        f.unlink()
    here.rmdir()
    r = cli.call(["replay", rec, "--out", there / "r"])
    assert r.rc == 0, r.err
    assert "matches the recording" in r.out


# -- 13. replay type-checks and exits non-zero on a mismatch ------------------------------

def _recording(cli, tmp_path: Path) -> Path:
    rec = tmp_path / "s.jsonl"
    r = cli.call(["drive", "paper-obstacles", "--keyboard", "--steps", "5", "--record", rec])
    assert r.rc == 0, r.err
    return rec


@pytest.mark.parametrize("key, value", [("valid", "false"), ("v_axis", True),
                                        ("omega_axis", "0.5"), ("t", None)])
def test_defect_13_replay_type_checks_step_lines(cli, tmp_path, key, value):
    import json

    rec = _recording(cli, tmp_path)
    lines = rec.read_text().splitlines()
    step = json.loads(lines[3])
    step[key] = value
    lines[3] = json.dumps(step)
    rec.write_text("\n".join(lines) + "\n")
    r = cli.call(["replay", rec, "--out", tmp_path / "r"])
    assert r.rc == 2, (r.out, r.err)
    assert r.error_line().startswith(f"error: {rec}: line 4.{key}: "), r.err


def test_defect_13_a_replay_that_differs_exits_1(cli, tmp_path):
    import json

    rec = _recording(cli, tmp_path)
    lines = rec.read_text().splitlines()
    step = json.loads(lines[3])
    step["v_axis"] = 1.0
    lines[3] = json.dumps(step)
    rec.write_text("\n".join(lines) + "\n")
    r = cli.call(["replay", rec, "--out", tmp_path / "r"])
    assert r.rc == 1, (r.out, r.err)
    assert r.err.startswith("warning: ") and "differs" in r.err


# -- minor ones of the command line ---------------------------------------------------------

@pytest.mark.parametrize("verb", [["run", "paper-obstacles"], ["replay", "{rec}"]])
def test_minor_out_empty_is_refused(cli, tmp_path, verb, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rec = _recording(cli, tmp_path) if "{rec}" in verb else None
    argv = [a.replace("{rec}", str(rec)) for a in verb] + ["--out", ""]
    before = sorted(p.name for p in tmp_path.iterdir())
    r = cli.call(argv)
    assert r.rc == 2
    assert r.error_line().startswith("error: argument: --out: "), r.err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_minor_figures_only_nomatch_creates_no_folder(cli, tmp_path):
    r = cli.call(["figures", "--only", "nomatch", "--out", tmp_path / "figs"])
    assert r.rc == 2
    assert not (tmp_path / "figs").exists()


def test_minor_a_stale_gif_is_not_left_beside_new_outputs(cli, tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "run.gif").write_bytes(b"GIF89a an earlier run")
    r = cli.run("paper-obstacles", *SHORT, "--out", out)
    assert r.rc == 0, r.err
    assert not (out / "run.gif").exists()


def test_minor_negative_seed_names_the_seed(cli, tmp_path):
    r = cli.run("paper-obstacles", *SHORT, "--seed", "-1", "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith("error: argument: --seed: "), r.err


def test_minor_a_backend_set_by_set_is_blamed_on_set(cli, tmp_path):
    r = cli.run("paper-obstacles", *SHORT, "--set", "sequencer.backend=nosuch",
                "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith("error: --set: sequencer.backend: "), r.err


def test_minor_workers_beyond_reason_are_refused(cli, tmp_path):
    spec = _spec(tmp_path, 'scenario = "paper-doorway"\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    r = cli.call(["sweep", spec, "--store", tmp_path / "s.sqlite", "--workers", "99999999999"])
    assert r.rc == 2
    assert r.error_line().startswith("error: argument: --workers: "), r.err
