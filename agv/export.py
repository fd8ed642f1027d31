"""Save results to MATLAB ``.mat`` and numpy ``.npz`` files, and load them back.

:func:`save` writes any dataclass of the package, a :class:`agv.simulation.Run`, a
:class:`agv.simulation.Batch`, a filter's or a Monte Carlo result, with everything it holds:
numpy arrays, numbers, strings, seeds, tuples and dicts of these, and nested dataclasses
(:class:`agv.measurements.Measurements`, the :class:`agv.scenario.Scenario` with its
sensors and :class:`agv.params.VehicleParams`). :func:`load` rebuilds the same object:
every array comes back with its shape, its dtype and its bits (NaN samples included), every
dataclass through its own constructor, so that its checks run again. No pickle is involved:
the file holds plain arrays and text, and a JSON description of the object, ``agv_schema``,
says what each field was.

In MATLAB
---------
Each field of the saved object is a variable of the file; a nested dataclass or dict is a
struct, a tuple or list a cell array, a string a char array, an array of strings a cell
array of char. Arrays keep their shape and index order: a batch's ``x`` of shape
(runs, N + 1, 6) is a runs x (N + 1) x 6 array, ``x(i, k, j)`` is ``x[i - 1, k - 1, j - 1]``
in Python; one-dimensional arrays are columns. A batch of the case study, say::

    S = load('batch.mat');                  % or: load batch.mat
    size(S.x)                               % 1000 601 6: runs x time x state
    plot(S.t, squeeze(S.x(1, :, 1)))         % run 1's x against time
    m = S.measurements;                     % times (n x 1), sensors (n x 1 cell),
    lidar = strcmp(m.sensors, 'x');         % values (runs x n, NaN = missing)
    plot(m.times(lidar), m.values(1, lidar))
    S.scenario.sensors{2}.period            % 0.08

``agv_schema`` is the JSON text that :func:`load` needs; MATLAB can ignore it. The files
are MATLAB 5 format (``scipy.io.savemat``), which MATLAB and GNU Octave read.

In an ``.npz`` file the nesting is in the names: ``measurements/values``,
``scenario/sensors/1/period``.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import os
import re
import zipfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io

#: The variable that holds the object's description in every file.
SCHEMA_NAME = "agv_schema"
#: The file formats, by suffix.
FORMATS = (".mat", ".npz")
#: A MATLAB variable or struct field name (``namelengthmax`` is 63).
_MATLAB_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,62}")
_INT64 = np.iinfo(np.int64)
#: Array dtypes stored as they are: bool, integers, floats, complex, text.
_ARRAY_KINDS = "biufcU"


def save(path: str | os.PathLike[str], result: object) -> None:
    """Write ``result`` to a ``.mat`` or ``.npz`` file, by the suffix of ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (overwritten if it exists); its suffix picks the format.
    result : dataclass instance
        What to save: its fields become the file's variables. Fields may hold numpy arrays
        (bool, numbers or text), numbers, strings, ``None``, numpy SeedSequences, tuples,
        lists and dicts (with keys that are MATLAB names) of these, and other dataclasses.

    Raises
    ------
    ValueError
        If the suffix is not ``.mat`` or ``.npz``, a field or key is not a valid MATLAB
        name, or an integer does not fit in 64 bits.
    TypeError
        If ``result`` is not a dataclass instance or holds a value of another kind; the
        message names the field.
    """
    path, suffix = _path(path)
    if not _is_dataclass_instance(result):
        raise TypeError(f"result must be a dataclass instance, got {type(result).__name__}")
    data, schema = _encode(result, "result")
    if SCHEMA_NAME in data:
        raise ValueError(f"result must not have a field called {SCHEMA_NAME!r}")
    text = json.dumps(schema)
    if suffix == ".mat":
        variables = {name: _matlab(value) for name, value in data.items()}
        variables[SCHEMA_NAME] = text
        scipy.io.savemat(path, variables, oned_as="column", long_field_names=True)
    else:
        arrays = dict(_flatten(data, ""))
        arrays[SCHEMA_NAME] = np.asarray(text)
        # What np.savez writes, without its keyword arguments in the way of field names.
        with zipfile.ZipFile(path, "w") as archive:
            for name, array in arrays.items():
                with archive.open(f"{name}.npy", "w", force_zip64=True) as entry:
                    np.lib.format.write_array(entry, array, allow_pickle=False)


def load(path: str | os.PathLike[str], *, classes: Iterable[type] = ()) -> Any:
    """Read back what :func:`save` wrote.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.mat`` or ``.npz`` file written by :func:`save`.
    classes : iterable of type
        Dataclasses from outside the ``agv`` package that the file may hold. The package's
        own are found by name; no other module is imported.

    Returns
    -------
    object
        The saved object, rebuilt; its arrays are read-only.

    Raises
    ------
    ValueError
        If the suffix is unknown, the file has no ``agv_schema``, or it names a class that
        is neither in the package nor in ``classes``.
    """
    path, suffix = _path(path)
    known = {_class_name(cls): cls for cls in classes}
    if suffix == ".mat":
        variables = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
        tree = {name: _from_matlab(value) for name, value in variables.items()}
    else:
        with np.load(path, allow_pickle=False) as archive:
            tree = _unflatten({name: archive[name] for name in archive.files})
    if SCHEMA_NAME not in tree:
        raise ValueError(f"{path} has no {SCHEMA_NAME!r}: it was not written by agv.export")
    schema = json.loads(_text(tree.pop(SCHEMA_NAME)))
    return _Decoder(known, squeezed=suffix == ".mat").decode(tree, schema, "result")


def _path(path: str | os.PathLike[str]) -> tuple[Path, str]:
    if not isinstance(path, str | os.PathLike):
        raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    path = Path(path)
    if path.suffix not in FORMATS:
        raise ValueError(f"path must end in one of {FORMATS}, got {str(path)!r}")
    return path, path.suffix


def _is_dataclass_instance(value: object) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _class_name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _check_name(name: object, where: str) -> str:
    if not isinstance(name, str) or not _MATLAB_NAME.fullmatch(name):
        raise ValueError(
            f"{where}: {name!r} is not a MATLAB name (a letter, then up to 62 letters, "
            "digits or underscores)"
        )
    return name


# Encoding: an object becomes a tree of dicts, lists and leaves, and its schema ------------


def _encode(value: object, where: str) -> tuple[Any, dict[str, Any]]:
    """The value as a format-neutral tree (dicts, lists, arrays, numbers, strings) and the
    schema that tells how to rebuild it."""
    if _is_dataclass_instance(value):
        names = [field.name for field in dataclasses.fields(value) if field.init]
        data, fields = _encode_fields({n: getattr(value, n) for n in names}, where, keys=False)
        return data, {"kind": "dataclass", "class": _class_name(type(value)), "fields": fields}
    if isinstance(value, np.random.SeedSequence):
        entropy = value.entropy
        parts = {
            "entropy": str(entropy) if isinstance(entropy, int) else [str(e) for e in entropy],
            "spawn_key": np.array(value.spawn_key, dtype=np.int64),
            "pool_size": value.pool_size,
            "n_children_spawned": value.n_children_spawned,
        }
        data, fields = _encode_fields(parts, where, keys=False)
        return data, {"kind": "seed_sequence", "fields": fields}
    if isinstance(value, Mapping):
        data, fields = _encode_fields(value, where, keys=True)
        return data, {"kind": "dict", "fields": fields}
    if isinstance(value, tuple | list):
        encoded = [_encode(item, f"{where}[{i}]") for i, item in enumerate(value)]
        kind = "tuple" if isinstance(value, tuple) else "list"
        return [data for data, _ in encoded], {"kind": kind, "items": [s for _, s in encoded]}
    return _encode_leaf(value, where)


def _encode_fields(
    values: Mapping[Any, object], where: str, *, keys: bool
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Encode attributes (``where.name``) or, with ``keys``, a dict's items."""
    data, fields = {}, {}
    for name, item in values.items():
        inner = f"{where}[{name!r}]" if keys else f"{where}.{name}"
        _check_name(name, inner)
        data[name], fields[name] = _encode(item, inner)
    return data, fields


def _encode_leaf(value: object, where: str) -> tuple[Any, dict[str, Any]]:
    if value is None:
        return np.zeros((0, 0)), {"kind": "none"}
    if isinstance(value, bool | np.bool_):
        return bool(value), {"kind": "bool"}
    if isinstance(value, int | np.integer):
        if not _INT64.min <= value <= _INT64.max:
            raise ValueError(f"{where}: the integer {value} does not fit in 64 bits")
        return np.int64(value), {"kind": "int"}
    if isinstance(value, float | np.floating):
        return float(value), {"kind": "float"}
    if isinstance(value, str):
        return value, {"kind": "str"}
    if isinstance(value, np.ndarray) and value.dtype.kind in _ARRAY_KINDS:
        schema = {"kind": "array", "dtype": value.dtype.str, "shape": list(value.shape)}
        return value, schema
    if isinstance(value, np.ndarray):
        raise TypeError(f"{where}: cannot save an array of dtype {value.dtype}")
    raise TypeError(f"{where}: cannot save a {type(value).__name__}")


def _matlab(value: Any) -> Any:
    """The tree in the shapes savemat writes as MATLAB types: cells for lists and texts."""
    if isinstance(value, dict):
        return {name: _matlab(item) for name, item in value.items()}
    if isinstance(value, list):
        return _cell([_matlab(item) for item in value], (len(value),))
    if isinstance(value, np.ndarray) and value.dtype.kind == "U":
        return _cell(value.ravel().tolist(), value.shape)
    return value


def _cell(items: list[Any], shape: tuple[int, ...]) -> np.ndarray:
    # Filled one by one: numpy would turn a list of equal arrays into one array.
    cell = np.empty(len(items), dtype=object)
    for index, item in enumerate(items):
        cell[index] = item
    return cell.reshape(shape)


def _from_matlab(node: Any) -> Any:
    """loadmat's structs as dicts, inside cells too (its ``simplify_cells`` looks only at a
    cell's first element)."""
    if isinstance(node, scipy.io.matlab.mat_struct):
        return {name: _from_matlab(getattr(node, name)) for name in node._fieldnames}
    if isinstance(node, np.ndarray) and node.dtype == object:
        return _cell([_from_matlab(item) for item in node.ravel()], node.shape)
    return node


def _flatten(value: Any, prefix: str) -> Iterator[tuple[str, np.ndarray]]:
    """The tree's leaves as ``.npz`` entries named by their path, ``a/b/0``."""
    if isinstance(value, dict | list):
        items = value.items() if isinstance(value, dict) else enumerate(value)
        for key, item in items:
            yield from _flatten(item, f"{prefix}/{key}" if prefix else str(key))
    else:
        yield prefix, np.asarray(value)


def _unflatten(arrays: Mapping[str, np.ndarray]) -> dict[str, Any]:
    tree: dict[str, Any] = {}
    for name, array in arrays.items():
        *parents, leaf = name.split("/")
        node = tree
        for parent in parents:
            node = node.setdefault(parent, {})
        node[leaf] = array
    return tree


# Decoding: the schema walks the tree that loadmat or np.load gives ------------------------


def _text(node: Any) -> str:
    """A string from a loaded leaf: a str, a 0-d text array, or an empty char array."""
    if isinstance(node, str):
        return node
    array = np.asarray(node)
    return "" if array.size == 0 else str(array.item())


@dataclasses.dataclass(frozen=True)
class _Decoder:
    """Rebuilds objects from a loaded tree; ``squeezed`` for loadmat's, which has lost
    every axis of length one (a one-element cell is its element)."""

    classes: dict[str, type]
    squeezed: bool

    def decode(self, node: Any, schema: dict[str, Any], where: str) -> Any:
        kind = schema["kind"]
        if kind in ("dataclass", "seed_sequence", "dict"):
            cls = self._class(schema["class"], where) if kind == "dataclass" else None
            fields = {
                name: self.decode(self._child(node, name, where), inner, f"{where}.{name}")
                for name, inner in schema["fields"].items()
            }
            if cls is not None:
                return cls(**fields)
            return _seed_sequence(fields) if kind == "seed_sequence" else fields
        if kind in ("tuple", "list"):
            items = [
                self.decode(item, inner, f"{where}[{i}]")
                for i, (item, inner) in enumerate(
                    zip(self._items(node, len(schema["items"])), schema["items"], strict=True)
                )
            ]
            return tuple(items) if kind == "tuple" else items
        if node is None:
            raise ValueError(f"{where} is missing from the file")
        return _decode_leaf(node, schema, where)

    def _child(self, node: Any, name: str, where: str) -> Any:
        # An .npz file has no entry for an empty container, and None stands for it.
        if not isinstance(node, dict):
            raise ValueError(f"{where} should be a struct in the file, got {type(node).__name__}")
        return node.get(name)

    def _items(self, node: Any, count: int) -> list[Any]:
        if count == 0:
            return []
        if not self.squeezed:
            return [node[str(index)] for index in range(count)]
        return [node] if count == 1 else list(node)

    def _class(self, name: str, where: str) -> type:
        if name in self.classes:
            return self.classes[name]
        module, _, qualname = name.partition(":")
        if module == "agv" or module.startswith("agv."):
            found: Any = importlib.import_module(module)
            for part in qualname.split("."):
                found = getattr(found, part, None)
            if isinstance(found, type) and dataclasses.is_dataclass(found):
                return found
        raise ValueError(
            f"{where}: the file holds a {name}, which is not a dataclass of the agv package; "
            "pass it in classes= to load it"
        )


def _decode_leaf(node: Any, schema: dict[str, Any], where: str) -> Any:
    kind = schema["kind"]
    if kind == "none":
        return None
    if kind == "str":
        return _text(node)
    if kind in ("bool", "int", "float"):
        return {"bool": bool, "int": int, "float": float}[kind](np.asarray(node).item())
    dtype, shape = np.dtype(schema["dtype"]), tuple(schema["shape"])
    if dtype.kind == "U":
        texts = [node] if isinstance(node, str) else np.asarray(node, dtype=object).ravel()
        array = np.array([_text(text) for text in texts], dtype=dtype)
    else:
        array = np.array(node, dtype=dtype)
    if array.size != int(np.prod(shape)):
        raise ValueError(f"{where} has {array.size} values in the file, expected shape {shape}")
    array = array.reshape(shape)
    array.setflags(write=False)
    return array


def _seed_sequence(fields: dict[str, Any]) -> np.random.SeedSequence:
    entropy = fields["entropy"]
    return np.random.SeedSequence(
        int(entropy) if isinstance(entropy, str) else [int(part) for part in entropy],
        spawn_key=tuple(int(key) for key in fields["spawn_key"]),
        pool_size=fields["pool_size"],
        n_children_spawned=fields["n_children_spawned"],
    )
