"""Validating our answers against the vendored OpenAPI files in ``schemas/`` (see ``schemas/*/README.md``).

Each file is one ``referencing`` resource at the URI of its path, so a ``$ref`` such as
``#/components/schemas/Time`` inside it resolves within that file; a schema object is checked with
openapi-schema-validator's OpenAPI 3.0 validator (JSON Schema draft 4 plus ``nullable`` and the OpenAPI
formats; ``format: date-time`` is checked as RFC 3339).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import yaml
from openapi_schema_validator import OAS30Validator, oas30_format_checker
from referencing import Registry, Resource
from referencing.jsonschema import DRAFT4

__all__ = ["SCHEMAS", "F3548", "F3411", "validator", "errors"]

SCHEMAS = Path(__file__).resolve().parents[1] / "schemas"
F3548 = SCHEMAS / "astm-f3548-21" / "utm.yaml"
F3411 = SCHEMAS / "astm-f3411-22a" / "canonical.yaml"


@cache
def _registry(path: Path) -> tuple[str, Registry]:
    uri = path.as_uri()
    document = yaml.safe_load(path.read_text(encoding="utf-8"))
    return uri, Registry().with_resource(uri, Resource.from_contents(document, default_specification=DRAFT4))


@cache
def validator(path: Path, schema: str) -> OAS30Validator:
    """A validator of ``components/schemas/<schema>`` of the OpenAPI file ``path``."""
    uri, registry = _registry(path)
    return OAS30Validator({"$ref": f"{uri}#/components/schemas/{schema}"}, registry=registry,
                          format_checker=oas30_format_checker)


def errors(path: Path, schema: str, instance) -> list[str]:
    """Every way ``instance`` breaks ``schema`` of ``path``, one line each (``at.path: message``)."""
    found = validator(path, schema).iter_errors(instance)
    return sorted(f"{'.'.join(str(p) for p in e.absolute_path) or '(top)'}: {e.message}" for e in found)
