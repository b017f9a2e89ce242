"""The two plug-point helpers every layer uses: registries and field-path errors."""

import pickle

import pytest

from railtune.core.errors import RailtuneError
from railtune.core.registry import Registry
from railtune.problemfile.errors import ProblemFileError, in_file, located, where


def test_registry_lookup_names_the_closest_and_all_entries():
    models = Registry("damper model", {"one-mass": 1, "two-mass": 2})
    assert models.lookup("two-mass") == 2
    assert list(models) == ["one-mass", "two-mass"]
    with pytest.raises(RailtuneError, match=r"unknown damper model 'two-mas'; did you mean "
                                            r"'two-mass'\? the registered damper models are "
                                            r"'one-mass', 'two-mass'"):
        models.lookup("two-mas")


def test_registry_refuses_a_second_entry_under_one_name_and_undoes_a_temporary_one():
    models = Registry("material", {"constant-loss": 1})
    with pytest.raises(RailtuneError, match="already registered"):
        models.register("constant-loss", 2)
    with models.registered("rubber", 3):
        assert models.lookup("rubber") == 3
    assert "rubber" not in models
    with pytest.raises(RailtuneError, match="unknown material 'rubber'"):
        models.unregister("rubber")


def test_a_field_error_is_told_in_the_files_words():
    error = RailtuneError("give at least 70", field="support.sleepers", value=60)
    with pytest.raises(ProblemFileError) as caught, in_file("track.toml"):
        raise error
    assert str(caught.value) == "track.toml: [support] sleepers = 60: give at least 70"
    assert caught.value.field == "support.sleepers"
    assert where("noise.contact.half_length") == "[noise.contact] half_length"
    assert where("name") == "name"


def test_an_error_without_a_field_passes_unchanged():
    plain = RailtuneError("no field")
    assert located(plain, "a.toml") is plain
    with pytest.raises(RailtuneError) as caught, in_file("a.toml"):
        raise plain
    assert caught.value is plain
    already = ProblemFileError("a.toml: [rail] E = -1: positive")
    assert located(already, "b.toml") is already


def test_field_and_value_survive_a_process_pool():
    error = pickle.loads(pickle.dumps(RailtuneError("m", field="noise.speed", value=[80.0])))
    assert (str(error), error.field, error.value) == ("m", "noise.speed", [80.0])
