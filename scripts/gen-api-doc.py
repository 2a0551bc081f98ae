#!/usr/bin/env python3
"""Renders docs/api.md from utcell's OpenAPI document (python3 standard library only).

    python3 scripts/gen-api-doc.py --server build/release/server/utcell-server -o docs/api.md
    python3 scripts/gen-api-doc.py openapi.json -o docs/api.md
    python3 scripts/gen-api-doc.py http://127.0.0.1:8080/api/v1/openapi.json > docs/api.md

With --server the script starts that binary on 127.0.0.1, a free port and an in-memory
database, reads GET /api/v1/openapi.json and stops it again. Every operation is listed
with its summary, description, security, parameters, request body (media types and the
body's fields) and responses (status codes, media types and a success body's fields),
grouped by tag; then the component schemas.
"""
import argparse
import json
import re
import subprocess
import sys
import time
import urllib.request

REGENERATE = "python3 scripts/gen-api-doc.py --server build/release/server/utcell-server -o docs/api.md"
METHODS = ("get", "put", "post", "delete", "patch", "head", "options", "trace")
FIELD_DEPTH = 3  # nested object fields are listed down to a.b.c


def fetch_from_server(binary, timeout_s=30.0):
    proc = subprocess.Popen([binary, "--bind", "127.0.0.1", "--port", "0", "--db", ":memory:"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        deadline = time.monotonic() + timeout_s
        url = None
        while url is None:
            line = proc.stdout.readline()
            if not line:
                raise SystemExit("gen-api-doc: %s exited before it listened" % binary)
            m = re.match(r"listening on (http://127\.0\.0\.1:\d+)\s*$", line)
            if m:
                url = m.group(1)
            elif time.monotonic() > deadline:
                raise SystemExit("gen-api-doc: no 'listening on' line from %s" % binary)
        with urllib.request.urlopen(url + "/api/v1/openapi.json", timeout=timeout_s) as r:
            return json.load(r)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def load(source):
    if source.startswith(("http://", "https://")):
        with urllib.request.urlopen(source, timeout=30) as r:
            return json.load(r)
    with open(source, encoding="utf-8") as f:
        return json.load(f)


class Doc:
    def __init__(self, spec):
        self.spec = spec

    def resolve(self, obj):
        """Follows local $refs ("#/components/..."); returns (object, ref name or None)."""
        name = None
        seen = 0
        while isinstance(obj, dict) and "$ref" in obj and seen < 32:
            ref = obj["$ref"]
            if not ref.startswith("#/"):
                return obj, ref
            name = ref.rsplit("/", 1)[-1]
            target = self.spec
            for part in ref[2:].split("/"):
                part = part.replace("~1", "/").replace("~0", "~")
                target = target.get(part, {}) if isinstance(target, dict) else {}
            obj = target
            seen += 1
        return obj, name

    def type_of(self, schema):
        """A short type: integer, string (enum: a | b), array of number, Problem, ..."""
        if not isinstance(schema, dict):
            return ""
        if "$ref" in schema:
            target, name = self.resolve(schema)
            if name and name in self.spec.get("components", {}).get("schemas", {}):
                return "[%s](#schema-%s)" % (name, slug(name))
            return self.type_of(target)
        for key, word in (("oneOf", " or "), ("anyOf", " or "), ("allOf", " and ")):
            if key in schema:
                return word.join(filter(None, (self.type_of(s) for s in schema[key])))
        t = schema.get("type", "")
        if isinstance(t, list):
            t = " or ".join(t)
        if t == "array" and "items" in schema:
            t = "array of " + self.type_of(schema["items"])
        if "format" in schema:
            t += " (%s)" % schema["format"]
        if "enum" in schema:
            t = (t + " " if t else "") + "(one of " + ", ".join(
                "`%s`" % json.dumps(v) for v in schema["enum"]) + ")"
        if "const" in schema:
            t = (t + " " if t else "") + "(`%s`)" % json.dumps(schema["const"])
        return t

    def fields(self, schema, prefix="", depth=1, seen=()):
        """Rows (name, type, required, description) of an object schema's properties."""
        schema, name = self.resolve(schema)
        if not isinstance(schema, dict) or name in seen:
            return []
        seen = seen + (name,) if name else seen
        rows = []
        for part in schema.get("allOf", []):
            rows += self.fields(part, prefix, depth, seen)
        required = set(schema.get("required", []))
        for key, sub in schema.get("properties", {}).items():
            full = prefix + key
            resolved, _ = self.resolve(sub)
            rows.append((full, self.type_of(sub), key in required, describe(resolved)))
            if depth < FIELD_DEPTH and isinstance(resolved, dict) and "properties" in resolved:
                rows += self.fields(sub, full + ".", depth + 1, seen)
        return rows


def describe(schema):
    if not isinstance(schema, dict):
        return ""
    parts = []
    if schema.get("description"):
        parts.append(schema["description"])
    if "default" in schema:
        parts.append("default `%s`" % json.dumps(schema["default"]))
    bounds = [("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"),
              ("exclusiveMaximum", "<")]
    for key, sign in bounds:
        if isinstance(schema.get(key), (int, float)) and not isinstance(schema.get(key), bool):
            parts.append("%s %s" % (sign, schema[key]))
    return "; ".join(parts)


def cell(text):
    return " ".join(str(text).split()).replace("|", "\\|")


def slug(text):
    """GitHub's heading anchor: lower case, punctuation dropped, spaces to hyphens."""
    text = text.lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def render(spec):
    doc = Doc(spec)
    info = spec.get("info", {})
    out = []
    out.append("# HTTP API reference")
    out.append("")
    out.append("<!-- Generated by scripts/gen-api-doc.py; do not edit. Regenerate with:")
    out.append("     " + REGENERATE + " -->")
    out.append("")
    out.append("This page is generated from the OpenAPI document that the server serves at "
               "`GET /api/v1/openapi.json` (OpenAPI %s, %s %s). To regenerate it after "
               "building the server:" % (spec.get("openapi", "?"), info.get("title", ""),
                                         info.get("version", "")))
    out.append("")
    out.append("    " + REGENERATE)
    out.append("")
    if info.get("description"):
        out.append(" ".join(info["description"].split()))
        out.append("")
    out.append("Paths are relative to the server's address (e.g. `http://127.0.0.1:8080`). "
               "Errors are RFC 9457 `application/problem+json`; a validation error's "
               "`errors[].pointer` is a JSON Pointer into the request.")
    out.append("")

    schemes = spec.get("components", {}).get("securitySchemes", {})
    if schemes:
        out.append("## Security")
        out.append("")
        for name, scheme in schemes.items():
            scheme, _ = doc.resolve(scheme)
            kind = scheme.get("type", "")
            if scheme.get("scheme"):
                kind += ", " + scheme["scheme"]
            line = "- `%s` (%s)" % (name, kind)
            if scheme.get("description"):
                line += ": " + " ".join(scheme["description"].split())
            out.append(line)
        out.append("")

    operations = []  # (tag, path, method, op)
    for path, item in spec.get("paths", {}).items():
        item, _ = doc.resolve(item)
        shared = item.get("parameters", [])
        for method in METHODS:
            if method in item:
                op = item[method]
                tag = (op.get("tags") or ["other"])[0]
                operations.append((tag, path, method, op, shared))
    tag_order = [t["name"] for t in spec.get("tags", []) if "name" in t]
    for tag, *_ in operations:
        if tag not in tag_order:
            tag_order.append(tag)
    tag_text = {t["name"]: t.get("description", "") for t in spec.get("tags", []) if "name" in t}

    out.append("## Operations")
    out.append("")
    out.append("| method | path | summary |")
    out.append("|---|---|---|")
    for tag in tag_order:
        for t, path, method, op, _ in operations:
            if t == tag:
                title = "%s %s" % (method.upper(), path)
                out.append("| %s | [`%s`](#%s) | %s |" % (method.upper(), path, slug(title),
                                                         cell(op.get("summary", ""))))
    out.append("")

    for tag in tag_order:
        out.append("## %s" % tag)
        out.append("")
        if tag_text.get(tag):
            out.append(" ".join(tag_text[tag].split()))
            out.append("")
        for t, path, method, op, shared in operations:
            if t != tag:
                continue
            out += render_operation(doc, spec, path, method, op, shared)

    schemas = spec.get("components", {}).get("schemas", {})
    if schemas:
        out.append("## Schemas")
        out.append("")
        for name, schema in schemas.items():
            out.append('<a id="schema-%s"></a>' % slug(name))
            out.append("")
            out.append("### %s" % name)
            out.append("")
            if isinstance(schema, dict) and schema.get("description"):
                out.append(" ".join(schema["description"].split()))
                out.append("")
            rows = doc.fields(schema)
            if rows:
                out += field_table(rows)
            else:
                out.append("Type: %s." % (doc.type_of(schema) or "any"))
                out.append("")
    return "\n".join(out).rstrip() + "\n"


def field_table(rows):
    out = ["| field | type | required | description |", "|---|---|---|---|"]
    for name, type_, required, text in rows:
        out.append("| `%s` | %s | %s | %s |" % (name, cell(type_), "yes" if required else "",
                                               cell(text)))
    out.append("")
    return out


def render_operation(doc, spec, path, method, op, shared):
    out = ["### %s %s" % (method.upper(), path), ""]
    if op.get("summary"):
        out.append(" ".join(op["summary"].split()) + ("" if op["summary"].endswith(".") else "."))
        out.append("")
    if op.get("description"):
        out.append(" ".join(op["description"].split()))
        out.append("")
    if op.get("deprecated"):
        out.append("Deprecated.")
        out.append("")
    security = op.get("security", spec.get("security"))
    if security == [] and spec.get("security"):
        out.append("Security: none.")
        out.append("")
    elif security:
        names = sorted({name for req in security for name in req})
        anonymous = any(not req for req in security)
        out.append("Security: %s%s." % (", ".join("`%s`" % n for n in names),
                                       " (optional)" if anonymous else ""))
        out.append("")

    params = {}
    for p in list(shared) + list(op.get("parameters", [])):
        p, _ = doc.resolve(p)
        params[(p.get("in"), p.get("name"))] = p
    if params:
        out.append("Parameters:")
        out.append("")
        out.append("| name | in | type | required | description |")
        out.append("|---|---|---|---|---|")
        for p in params.values():
            schema = p.get("schema", {})
            text = " ".join(filter(None, [p.get("description", ""), describe(doc.resolve(schema)[0])]))
            if "example" in p:
                text += (" " if text else "") + "Example: `%s`." % json.dumps(p["example"])
            out.append("| `%s` | %s | %s | %s | %s |" % (
                p.get("name", ""), p.get("in", ""), cell(doc.type_of(schema)),
                "yes" if p.get("required") else "", cell(text)))
        out.append("")

    if "requestBody" in op:
        body, _ = doc.resolve(op["requestBody"])
        content = body.get("content", {})
        out.append("Request body%s: %s." % (" (required)" if body.get("required") else "",
                                            ", ".join("`%s`" % m for m in content) or "none"))
        out.append("")
        if body.get("description"):
            out.append(" ".join(body["description"].split()))
            out.append("")
        for media, entry in content.items():
            schema = entry.get("schema")
            if schema is None:
                continue
            rows = doc.fields(schema)
            if rows:
                if len(content) > 1:
                    out.append("`%s` fields:" % media)
                    out.append("")
                out += field_table(rows)
            else:
                type_ = doc.type_of(schema)
                if type_ and type_ != "object":
                    out.append("`%s`: %s." % (media, type_))
                    out.append("")

    responses = op.get("responses", {})
    if responses:
        out.append("Responses:")
        out.append("")
        out.append("| status | description | media type |")
        out.append("|---|---|---|")
        for status, response in responses.items():
            response, _ = doc.resolve(response)
            media = []
            for m, entry in response.get("content", {}).items():
                type_ = doc.type_of(entry.get("schema", {}))
                media.append("`%s`%s" % (m, " (%s)" % type_ if type_ and type_ != "object" else ""))
            out.append("| %s | %s | %s |" % (status, cell(response.get("description", "")),
                                             cell(", ".join(media))))
        out.append("")
        for status, response in responses.items():
            if not str(status).startswith("2"):
                continue
            response, _ = doc.resolve(response)
            for media, entry in response.get("content", {}).items():
                rows = doc.fields(entry.get("schema", {}))
                if rows:
                    out.append("Response %s `%s` fields:" % (status, media))
                    out.append("")
                    out += field_table(rows)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("source", nargs="?", help="openapi.json file or http(s) URL")
    parser.add_argument("--server", help="utcell-server binary to start and ask")
    parser.add_argument("-o", "--output", help="file to write (default: stdout)")
    args = parser.parse_args()
    if bool(args.source) == bool(args.server):
        parser.error("give either an openapi.json (file or URL) or --server BINARY")
    spec = fetch_from_server(args.server) if args.server else load(args.source)
    text = render(spec)
    if args.output:
        with open(args.output, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
