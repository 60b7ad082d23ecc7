"""The npfield CLI: success paths and bad input (non-zero exit, clear message, no output)."""

import json
import subprocess
import sys

import pytest
import yaml

from helpers import ARM, FOLDED, REPO


def npfield(*args):
    return subprocess.run([sys.executable, "-m", "npfield_ros1.cli", *args], capture_output=True, text=True)


def _recipe(tmp_path, **over):
    fp = tmp_path / "footprints.yaml"
    fp.write_text(yaml.safe_dump({"footprints": {"husky_folded": FOLDED, "husky_arm": ARM}}))
    cfg = {"seed": 1, "num_submaps": 4, "stress_submaps": 1, "workers": 1, "footprints_file": str(fp),
           "sources": [{"kind": "city", "count": 1, "size_m": 10.0}]}
    cfg.update(over)
    p = tmp_path / "dataset.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def test_generate_show_export_verify(tmp_path):
    r = npfield("dataset", "generate", "--config", str(_recipe(tmp_path)), "--out", str(tmp_path / "d"), "--quiet")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1])["submaps"] == 4
    assert npfield("dataset", "verify", "--data", str(tmp_path / "d")).returncode == 0
    assert npfield("dataset", "show", "--data", str(tmp_path / "d"), "--out", str(tmp_path / "s.png")).returncode == 0
    r = npfield("dataset", "export", "--data", str(tmp_path / "d"), "--out", str(tmp_path / "e.npy"), "--split", "all")
    assert r.returncode == 0 and "wrote 6200000 rows" in r.stdout


def test_generate_from_map_files(tmp_path):
    m = tmp_path / "street.map"
    rows = ["." * 80 for _ in range(80)]
    rows[40] = "@" * 30 + "." * 50
    m.write_text("type octile\nheight 80\nwidth 80\nmap\n" + "\n".join(rows) + "\n")
    r = npfield("dataset", "generate", "--config", str(_recipe(tmp_path)), "--out", str(tmp_path / "d"),
                "--maps", str(m), "--submaps", "3", "--quiet")
    assert r.returncode == 0, r.stderr


def test_bad_inputs_fail_cleanly(tmp_path):
    bad_map = tmp_path / "bad.map"
    bad_map.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n.?.\n")
    cases = [
        (["--maps", str(bad_map)], "bad.map:6: unknown character"),
        (["--maps", str(tmp_path / "missing.map")], "missing.map not found"),
    ]
    for extra, msg in cases:
        out = tmp_path / "out"
        r = npfield("dataset", "generate", "--config", str(_recipe(tmp_path)), "--out", str(out), "--quiet", *extra)
        assert r.returncode == 2 and msg in r.stderr, r.stderr
        assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]
    r = npfield("dataset", "generate", "--config", str(_recipe(tmp_path, num_submaps="many")), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "num_submaps: expected an integer" in r.stderr
    r = npfield("dataset", "generate", "--config", str(_recipe(tmp_path, sources=[{"kind": "city", "size": 3}])), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "unknown field(s) size" in r.stderr
    fp = tmp_path / "fp.yaml"
    fp.write_text("footprints: {husky_folded: []}")
    r = npfield("dataset", "generate", "--config", str(_recipe(tmp_path, footprints_file=str(fp))), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "footprints.husky_folded: polygon is empty" in r.stderr
    r = npfield("dataset", "show", "--data", str(tmp_path), "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "no manifest.json" in r.stderr and not (tmp_path / "x.png").exists()
    assert not (tmp_path / "o").exists()


def test_package_recipe_loads():
    from npfield_ros1.dataset import DatasetConfig

    raw = yaml.safe_load((REPO / "config" / "dataset.yaml").read_text())
    cfg = DatasetConfig.from_yaml(REPO / "config" / "dataset.yaml")
    # Every top-level value of the file reaches the config (not only the defaults it repeats).
    for key, value in raw.items():
        if not isinstance(value, (dict, list)) or key == "footprints":
            assert getattr(cfg, key) == value, key
    assert [s.kind for s in cfg.sources] == [s["kind"] for s in raw["sources"]]
    assert cfg.num_variants == 1 + raw["obstacle"]["headings"] * raw["obstacle"]["horizon"]
    assert cfg.resolve(cfg.footprints_file).is_file()


def test_bench_commands_fail_cleanly(tmp_path):
    r = npfield("bench", "scenarios", "--set", "crowd", "--out", str(tmp_path / "x.json"))
    assert r.returncode == 2 and "unknown scenario set 'crowd'" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.json").exists()
    (tmp_path / "bad.json").write_text("[]")
    r = npfield("bench", "closed-loop", "--set", str(tmp_path / "bad.json"), "--out", str(tmp_path / "res"))
    assert r.returncode == 2 and "bad.json: not a scenario file" in r.stderr
    r = npfield("bench", "scenarios", "--set", "single", "--count", "2", "--out", str(tmp_path / "s.json"))
    assert r.returncode == 0 and "wrote 2 single scenes" in r.stdout
    r = npfield("bench", "closed-loop", "--set", str(tmp_path / "s.json"), "--planners", "npfield_ros1/DWA",
                "--out", str(tmp_path / "res"))
    assert r.returncode == 2 and "unknown planners npfield_ros1/DWA" in r.stderr


def _one_line_error(r, *fragments):
    """Exit 2, a single ``npfield: error:`` line naming what was wrong, nothing on stdout."""
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("npfield: error: "), r.stderr
    assert all(f in lines[0] for f in fragments), lines[0]
    assert r.stdout == ""


def test_demo_with_unknown_planner_or_scenario_is_one_line_and_exit_2(tmp_path):
    r = npfield("demo", "--planner", "npfield_ros1/DWA", "--out", str(tmp_path / "d.png"))
    _one_line_error(r, "unknown planner 'npfield_ros1/DWA'", "npfield_ros1/NPFieldGPT")
    r = npfield("demo", "--planner", "npfield_ros1/ThetaStar", "--scenario", "maze", "--out", str(tmp_path / "d.png"))
    _one_line_error(r, "unknown scenario 'maze'", "corridor_crossing")
    assert not list(tmp_path.iterdir())


def _project_errors():
    """Every error class the package raises on purpose: each subpackage's (its errors.py),
    the config and resource errors."""
    import importlib

    from npfield_ros1.config import ConfigError
    from npfield_ros1.resources import ResourceError

    out = [ConfigError, ResourceError]
    for path in sorted((REPO / "src" / "npfield_ros1").glob("*/errors.py")):
        mod = importlib.import_module("npfield_ros1.%s.errors" % path.parent.name)
        out += [v for v in vars(mod).values()
                if isinstance(v, type) and issubclass(v, Exception) and v.__module__ == mod.__name__]
    return out


def test_every_project_error_becomes_one_line_and_exit_2(monkeypatch, capsys):
    from npfield_ros1 import cli

    errors = _project_errors()
    assert len(errors) >= 17  # 14 subpackages' errors, the demo's, config and resources
    for cls in errors:
        def fail(args, cls=cls):
            raise cls("x.yaml: line 3:\n  bad value")  # a multi-line message (as YAML errors are)

        monkeypatch.setattr(cli, "cmd_verify", fail)
        assert cli.main(["dataset", "verify", "--data", "d"]) == 2, cls
        err = capsys.readouterr().err
        assert err == "npfield: error: x.yaml: line 3: bad value\n", (cls, err)


def test_a_bug_keeps_its_traceback(monkeypatch):
    from npfield_ros1 import cli

    def bug(args):
        raise ZeroDivisionError("a bug, not an input")

    monkeypatch.setattr(cli, "cmd_verify", bug)
    with pytest.raises(ZeroDivisionError):
        cli.main(["dataset", "verify", "--data", "d"])
