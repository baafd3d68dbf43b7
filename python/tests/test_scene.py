import math

import pytest

import cbdem
from conftest import SCENE


def test_with_returns_a_new_validated_scene():
    s = cbdem.Scene.load(SCENE)
    k1 = s.with_({"cap.k": 1})
    assert k1.to_dict()["cap"]["k"] == 1.0
    assert s.to_dict()["cap"]["k"] == 2.0
    assert s.with_(**{"cap.k": 1}).to_toml() == k1.to_toml()
    assert math.isinf(s.with_({"cap.k": float("inf")}).to_dict()["cap"]["k"])
    assert k1.name == s.name == "small_k2"
    # None removes the key: the default is back.
    plain = cbdem.Scene.from_dict({"lattice": {"rows": 13, "columns": 48},
                                   "loading": {"compressive_steps": 1}})
    reset = s.with_({"cap.k": None})
    assert "k" not in reset.to_dict(resolved=False)["cap"]
    assert reset.to_dict()["cap"]["k"] == plain.to_dict()["cap"]["k"]


def test_with_errors_name_the_field():
    s = cbdem.Scene.load(SCENE)
    with pytest.raises(ValueError, match=r"`material\.nu` = 0\.25 is out of range"):
        s.with_({"material.nu": 0.25})
    with pytest.raises(ValueError, match=r"`cap\.k` = -1 is out of range"):
        s.with_(**{"cap.k": -1})
    with pytest.raises(ValueError, match="unknown field `nuu`"):
        s.with_({"material.nuu": 0.1})
    with pytest.raises(ValueError, match=r"`cap\.k` is a value, not a table"):
        s.with_({"cap.k.x": 1})
    with pytest.raises(ValueError, match=r"`lattice\.rows`: invalid type: string \"thirteen\""):
        s.with_({"lattice.rows": "thirteen"})
    with pytest.raises(ValueError, match=r"`material\.nuu`: unknown field `nuu`"):
        cbdem.Scene.from_dict({"material": {"nuu": 1}})
    with pytest.raises(ValueError, match=r"`seeds\.factor`: a object is no scene value"):
        s.with_({"seeds.factor": object()})


def test_defaults_follow_a_changed_value():
    # A seed shape's places are the lattice's centre: they move with its size.
    base = cbdem.Scene.from_dict({"lattice": {"rows": 13, "columns": 48},
                                  "seeds": {"shape": "diamond"},
                                  "loading": {"compressive_steps": 10}}, name="plain")
    taller = base.with_({"lattice.rows": 21})
    assert base.name == taller.name == "plain"
    rows = [r for r, _ in base.to_dict()["seeds"]["elements"]]
    taller_rows = [r for r, _ in taller.to_dict()["seeds"]["elements"]]
    assert max(taller_rows) > max(rows)


def test_dicts_round_trip():
    s = cbdem.Scene.load(SCENE)
    assert cbdem.Scene.from_dict(s.to_dict(resolved=False)).to_toml() == s.to_toml()
    assert cbdem.Scene.from_dict(s.to_dict()).to_toml() == s.to_toml()
    assert cbdem.Scene.parse(s.to_toml()).to_toml() == s.to_toml()


def test_missing_and_bad_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        cbdem.Scene.load(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[lattice]\nrows = 13\n")
    with pytest.raises(ValueError, match=r"`lattice\.columns` is missing"):
        cbdem.Scene.load(bad)
    with pytest.raises(ValueError, match=r"`lattice\.columns` is missing"):
        cbdem.Scene.from_dict({"lattice": {"rows": 13}})
