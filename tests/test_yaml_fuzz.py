"""Fuzzing the YAML loader: whatever the file holds, ``load_config`` returns a Config or
raises ConfigError (never anything else), and ``mrta validate`` prints no traceback."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import typing
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mrta.cli import main
from mrta.config import Config, ConfigError, dump_config, load_config

FUZZ = settings(max_examples=100, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def _paths(cls: type = Config, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every key path of the schema, e.g. ('learning', 'reward', 'shape')."""
    out = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            out.append(prefix + (f.name,))
            out += _paths(tp, prefix + (f.name,))  # type: ignore[arg-type]
        else:
            out.append(prefix + (f.name,))
    return out


PATHS = _paths()
NAMES = sorted({p for path in PATHS for p in path})

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.integers(), st.floats(),
    st.sampled_from(["naive", "cheapest", "gaussian", "physics", "", "null", "1e400", "~"]),
    st.text(max_size=12))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.one_of(st.sampled_from(NAMES), st.text(max_size=6)),
                                                 inner, max_size=4)), max_leaves=12)
keys = st.one_of(st.sampled_from(NAMES), st.text(max_size=10), st.integers(-3, 3), st.booleans())


@st.composite
def schema_documents(draw: st.DrawFn) -> dict[Any, Any]:
    """Mappings that mostly follow the schema's key paths, with random values and keys."""
    doc: dict[Any, Any] = {}
    for path in draw(st.lists(st.sampled_from(PATHS), max_size=8)):
        node = doc
        for part in path[:-1]:
            if not isinstance(node.get(part), dict):
                node[part] = {}
            node = node[part]
        node[path[-1]] = draw(values)
    for _ in range(draw(st.integers(0, 2))):
        doc[draw(keys)] = draw(values)
    return doc


def check_file(path: Path) -> None:
    """load_config gives a Config or ConfigError; `mrta validate` exits 0/2 without a traceback."""
    try:
        cfg = load_config(path)
    except ConfigError as exc:
        msg = str(exc)
        assert msg.startswith(f"{path}: ") and "\n" not in msg and len(msg) < 1000, msg
        expected_rc = 2
    else:
        assert isinstance(cfg, Config)
        expected_rc = 0
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = main(["validate", str(path)])
    assert rc == expected_rc
    assert "Traceback" not in err.getvalue()
    if rc == 2:
        assert err.getvalue().startswith("mrta: error: ") and err.getvalue().count("\n") == 1


@FUZZ
@given(doc=schema_documents())
def test_random_mappings(doc: dict[Any, Any], tmp_path: Path) -> None:
    path = tmp_path / "fuzz.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    check_file(path)


@FUZZ
@given(text=st.one_of(st.text(max_size=200),
                      st.text(alphabet=st.sampled_from(list(":-[]{}&*!|>'\"#%@`?,\n\t ab1.~<=")),
                              max_size=120)))
def test_random_text(text: str, tmp_path: Path) -> None:
    path = tmp_path / "fuzz.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    check_file(path)


@FUZZ
@given(data=st.data())
def test_mutated_valid_config(data: st.DataObject, tmp_path: Path) -> None:
    """Random edits of the resolved default config (deletes, inserts, replacements)."""
    text = dump_config(Config())
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        text = text[:i] + data.draw(st.text(alphabet=":- \n[]{}0123456789abcnul.'\"", max_size=6)) + text[j:]
    path = tmp_path / "fuzz.yaml"
    path.write_text(text, encoding="utf-8")
    check_file(path)


@FUZZ
@given(raw=st.binary(max_size=200))
def test_random_bytes(raw: bytes, tmp_path: Path) -> None:
    path = tmp_path / "fuzz.yaml"
    path.write_bytes(raw)
    check_file(path)


def test_fuzz_checker_can_fail(tmp_path: Path) -> None:
    """check_file rejects a loader that leaks another exception type."""
    import mrta.config.loading as config_module  # where load_config looks it up

    path = tmp_path / "ok.yaml"
    path.write_text("seed: 1\n", encoding="utf-8")
    real = config_module.config_from_dict

    def broken(data: Any, source: str = "<dict>") -> Config:
        raise KeyError("leak")

    config_module.config_from_dict = broken  # type: ignore[assignment]
    try:
        check_file(path)
    except KeyError:
        return
    finally:
        config_module.config_from_dict = real  # type: ignore[assignment]
    raise AssertionError("a leaked KeyError went unnoticed")
