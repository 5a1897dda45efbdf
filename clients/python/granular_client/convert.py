"""Messages of the service as plain Python values.

protobuf's own `MessageToDict` follows the JSON mapping: 64-bit integers become strings and
enums carry their prefixes ("RUN_STATE_RUNNING"). A researcher's script wants numbers and short
names, so the conversion here keeps ints as ints, gives enum values their name without the
type's prefix ("RUNNING", "A"), keeps the .proto field names (snake_case, as in the study file's
alternative spelling), gives unset `optional` fields as None and parses the JSON texts the
service carries (`details_json`, `analysis_json`) into `details` and `analysis`.
"""
from __future__ import annotations

import json
from typing import Any

from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

# JSON strings in messages that are more useful parsed: field -> key of the parsed value.
_JSON_FIELDS = {"details_json": "details", "analysis_json": "analysis"}


def _enum_name(field: FieldDescriptor, number: int) -> str | int:
    value = field.enum_type.values_by_number.get(number)
    if value is None:
        return number
    # RunState values are RUN_STATE_QUEUED ...; ShapeCase values are A, B, CUSTOM.
    prefix = "".join("_" + c if c.isupper() else c for c in field.enum_type.name)
    prefix = prefix.lstrip("_").upper() + "_"
    return value.name[len(prefix):] if value.name.startswith(prefix) else value.name


def _scalar(field: FieldDescriptor, value: Any) -> Any:
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        return to_dict(value)
    if field.type == FieldDescriptor.TYPE_ENUM:
        return _enum_name(field, value)
    return value


def to_dict(message: Message) -> dict[str, Any]:
    """Every field of `message` (set or not) as plain Python values."""
    out: dict[str, Any] = {}
    for field in message.DESCRIPTOR.fields:
        name = field.name
        if field.label == FieldDescriptor.LABEL_REPEATED:
            out[name] = [_scalar(field, v) for v in getattr(message, name)]
            continue
        tracks_presence = field.containing_oneof is not None or (
            field.type == FieldDescriptor.TYPE_MESSAGE) or getattr(field, "has_presence", False)
        if tracks_presence and not message.HasField(name):
            out[name] = None
            continue
        value = _scalar(field, getattr(message, name))
        if name in _JSON_FIELDS:
            out[_JSON_FIELDS[name]] = json.loads(value) if value else None
        else:
            out[name] = value
    return out


def flatten_result(result: dict[str, Any]) -> dict[str, Any]:
    """A RunResult dict with each {mean, std} pair as NAME_mean, NAME_std columns."""
    row: dict[str, Any] = {}
    for key, value in result.items():
        if isinstance(value, dict) and set(value) == {"mean", "std"}:
            row[key + "_mean"] = value["mean"]
            row[key + "_std"] = value["std"]
        elif key in ("details", "warnings"):
            continue  # nested: kept in the dicts, left out of the table
        else:
            row[key] = value
    return row


def dataframe(data):
    """A pandas DataFrame of rows (a list of dicts) or columns (a dict of lists); an ImportError
    naming the package when pandas is absent."""
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("pandas is needed for DataFrames (Debian: apt-get install "
                          "python3-pandas); the same data are available as lists of dicts") from e
    return pandas.DataFrame(data)
