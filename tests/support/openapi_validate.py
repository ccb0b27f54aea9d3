#!/usr/bin/python3
"""openapi_validate (test support): check recorded HTTP exchanges against openapi.yaml.

Usage: /usr/bin/python3 openapi_validate.py [--partial] OPENAPI_YAML EXCHANGE_DIR
(--partial: skip the check that every operation was exercised)

EXCHANGE_DIR holds one JSON file per exchange (written by
tests/test_openapi_conformance.c):
  {"name", "method", "path", "status", "content_type", "allow": str|null,
   "body": text, "request_content_type": str|null, "request": text|null,
   "validate_request": bool, "request_invalid": bool (optional),
   "headers": {name: value} (the response headers of RESPONSE_HEADERS present),
   "request_headers": [name] (the request headers sent, Content-Type aside),
   "keyed": bool (the daemon had an API key)}

For each exchange the operation (path + method) is looked up in the document;
an unknown path must be a documented-style 404 (components.responses.NotFound),
a known path with an undocumented method a 405 (MethodNotAllowed) whose Allow
header lists exactly the documented methods (HEAD and OPTIONS are implicit).
Otherwise the status must be one the operation documents, the content type one
its response documents, and the body must validate against that schema.  With
"validate_request" the request body must validate against the documented
request schema; with "request_invalid" (a 422 whose cause the schema can
express) it must not.  A 200 answer to a POST echoes the request's frame and
every member of its model.  Every operation of the document must be exercised at least
once (so a new endpoint cannot go unchecked), and every member of every
recorded 200 answer must be typed (a value of another type makes it fail).

OpenAPI 3.0 schemas are translated to JSON Schema draft 7 with the 3.0.3
semantics: nullable: true adds "null" to the schema's own type and nothing
else, so an enum must list null and an allOf/oneOf/$ref must itself admit
null for a null to pass (nullable without a type, or next to a $ref, is a
document error: it has no effect); a boolean exclusiveMinimum/Maximum becomes
the draft-7 number form; a discriminator must have a mapping whose values are
$refs to exactly the oneOf/anyOf schemas, each of which requires the property
and lists its mapping keys in an enum, and an instance is validated against
the schema its property value maps to (a value outside the mapping fails).
Every example in the document (media types, schemas, parameters, headers,
components.examples) must validate against its schema (strictly in
responses).  Recorded response headers (ETag, X-Cache, Retry-After,
WWW-Authenticate, Allow) must be documented for their response and match
their schema; a request header (If-None-Match) must be a documented parameter
of its operation; a 401 must come from an operation with security, and an
answer without a key from a keyed daemon from one with security: [].
Response schemas
are validated strictly: an object schema that lists properties and says nothing
about additionalProperties is closed, so an undocumented member of an answer is
a failure (the document must describe the answer completely).  Request schemas
are validated as written.  The document itself is checked for 3.0 mistakes the
validator would otherwise paper over (a numeric exclusiveMinimum, nullable
without a type, required members that are not declared properties).

Exit status 0 when everything conforms, 1 with one line per failure otherwise.
"""
import copy
import json
import os
import sys

import yaml
import jsonschema

METHODS = ("get", "put", "post", "delete", "options", "head", "patch", "trace")
# Response headers of the daemon that the document must describe where they occur.
RESPONSE_HEADERS = ("etag", "x-cache", "retry-after", "www-authenticate", "allow")
# Request headers that are credentials (described by securitySchemes, not parameters).
CREDENTIAL_HEADERS = ("authorization", "x-api-key")
DOC_ERRORS = []


SCHEMA_KEYWORDS = {
    "title", "multipleOf", "maximum", "exclusiveMaximum", "minimum", "exclusiveMinimum",
    "maxLength", "minLength", "pattern", "maxItems", "minItems", "uniqueItems",
    "maxProperties", "minProperties", "required", "enum", "type", "allOf", "oneOf",
    "anyOf", "not", "items", "properties", "additionalProperties", "description",
    "format", "default", "nullable", "discriminator", "readOnly", "writeOnly", "xml",
    "externalDocs", "example", "deprecated", "$ref"}


def check_doc_schema(s, where):
    """OpenAPI 3.0 rules a draft-7 validator would not notice."""
    if not isinstance(s, dict):
        return
    for k in s:
        if k not in SCHEMA_KEYWORDS and not str(k).startswith("x-"):
            # e.g. an unquoted comma in a flow-mapping description makes a bogus key
            DOC_ERRORS.append("%s: %r is not an OpenAPI 3.0 schema keyword" % (where, k))
    for k in ("exclusiveMinimum", "exclusiveMaximum"):
        if k in s and not isinstance(s[k], bool):
            DOC_ERRORS.append("%s: %s must be a boolean in OpenAPI 3.0 (with minimum/maximum)" % (where, k))
    for k in ("minimum", "maximum", "multipleOf", "minItems", "maxItems", "minLength",
              "maxLength", "minProperties", "maxProperties"):
        if k in s and (isinstance(s[k], bool) or not isinstance(s[k], (int, float))):
            DOC_ERRORS.append("%s: %s is %r, not a number (YAML 1.1 reads 1.0e6 as a string: "
                              "write 1.0e+6)" % (where, k, s[k]))
    if s.get("type") in ("number", "integer") and "default" in s and (
            isinstance(s["default"], bool) or not isinstance(s["default"], (int, float))):
        DOC_ERRORS.append("%s: default %r of a %s is not a number" % (where, s["default"], s["type"]))
    if s.get("nullable") and "type" not in s and "$ref" not in s:
        DOC_ERRORS.append("%s: nullable without type (no effect in OpenAPI 3.0.3)" % where)
    if "$ref" in s and len(s) > 1:
        DOC_ERRORS.append("%s: members next to $ref (%s) are ignored in OpenAPI 3.0"
                          % (where, ", ".join(sorted(k for k in s if k != "$ref"))))
    if s.get("nullable") and isinstance(s.get("enum"), list) and None not in s["enum"]:
        DOC_ERRORS.append("%s: nullable enum %r does not list null, so null is refused" % (where, s["enum"]))
    if "discriminator" in s:
        check_discriminator(s, where)
    if "type" in s and isinstance(s["type"], list):
        DOC_ERRORS.append("%s: type must be a single string in OpenAPI 3.0" % where)
    req = s.get("required")
    props = s.get("properties")
    if isinstance(req, list) and isinstance(props, dict):
        for r in req:
            if r not in props:
                DOC_ERRORS.append("%s: required member %r is not a declared property" % (where, r))


SPEC = {}
SCHEMA_EXAMPLES = {}   # where -> schema with an `example`, met while translating


def schema_at(ref):
    """The schema a local $ref names, or None."""
    if not isinstance(ref, str) or not ref.startswith("#/components/schemas/"):
        return None
    return SPEC.get("components", {}).get("schemas", {}).get(ref[len("#/components/schemas/"):])


def check_discriminator(s, where):
    """A discriminator selects a schema only through an explicit mapping to
    named schemas that are exactly the oneOf/anyOf branches."""
    d = s["discriminator"]
    prop = d.get("propertyName") if isinstance(d, dict) else None
    branches = s.get("oneOf") or s.get("anyOf")
    if not prop or not isinstance(branches, list):
        DOC_ERRORS.append("%s: discriminator needs propertyName and oneOf/anyOf" % where)
        return
    mapping = d.get("mapping")
    if not isinstance(mapping, dict) or not mapping:
        DOC_ERRORS.append("%s: discriminator without a mapping (implicit names are the schema "
                          "names, not the %s values)" % (where, prop))
        return
    refs = []
    for i, b in enumerate(branches):
        if not isinstance(b, dict) or set(b) != {"$ref"}:
            DOC_ERRORS.append("%s/%d: a discriminator cannot select an inline schema" % (where, i))
        else:
            refs.append(b["$ref"])
    if sorted(set(mapping.values())) != sorted(set(refs)):
        DOC_ERRORS.append("%s: discriminator mapping %s does not name exactly the branches %s"
                          % (where, sorted(set(mapping.values())), sorted(refs)))
    for key, ref in mapping.items():
        target = schema_at(ref)
        if target is None:
            DOC_ERRORS.append("%s: discriminator mapping %s -> %s is not a component schema" % (where, key, ref))
            continue
        if prop not in (target.get("required") or []):
            DOC_ERRORS.append("%s: %s does not require the discriminator %s" % (where, ref, prop))
        enum = ((target.get("properties") or {}).get(prop) or {}).get("enum")
        if not isinstance(enum, list) or key not in enum:
            DOC_ERRORS.append("%s: %s.%s does not list %r, its mapping key" % (where, ref, prop, key))


def discriminate(s, out):
    """draft-7 form of a (checked) discriminator: the property must be a mapping
    key, and the instance must validate against the schema that key names."""
    d = s.get("discriminator")
    if not isinstance(d, dict) or not isinstance(d.get("mapping"), dict) or not d.get("propertyName"):
        return out
    prop, mapping = d["propertyName"], d["mapping"]
    rules = [{"if": {"type": "object"},
              "then": {"required": [prop], "properties": {prop: {"enum": sorted(mapping)}}}}]
    for key, ref in sorted(mapping.items()):
        rules.append({"if": {"type": "object", "required": [prop], "properties": {prop: {"const": key}}},
                      "then": {"$ref": ref}})
    out.setdefault("allOf", [])
    out["allOf"] = list(out["allOf"]) + rules
    return out


def translate(s, strict, where="schema"):
    """OpenAPI 3.0 schema object -> draft-7 JSON Schema (new object)."""
    if isinstance(s, list):
        return [translate(x, strict, "%s/%d" % (where, i)) for i, x in enumerate(s)]
    if not isinstance(s, dict):
        return s
    check_doc_schema(s, where)
    if "example" in s and where not in SCHEMA_EXAMPLES:
        SCHEMA_EXAMPLES[where] = s
    if "$ref" in s:
        return {"$ref": s["$ref"]}
    out = {}
    bad_numbers = [k for k in ("minimum", "maximum", "multipleOf", "minItems", "maxItems")
                   if k in s and (isinstance(s[k], bool) or not isinstance(s[k], (int, float)))]
    for k, v in s.items():
        if k in ("discriminator", "example", "xml", "externalDocs", "deprecated",
                 "readOnly", "writeOnly", "nullable"):
            continue
        if k == "properties":
            out[k] = {name: translate(sub, strict, "%s/properties/%s" % (where, name))
                      for name, sub in v.items()}
        elif k in ("items", "additionalProperties", "not"):
            out[k] = translate(v, strict, "%s/%s" % (where, k)) if isinstance(v, (dict, list)) else v
        elif k in ("allOf", "oneOf", "anyOf"):
            out[k] = [translate(x, strict, "%s/%s/%d" % (where, k, i)) for i, x in enumerate(v)]
        elif k in bad_numbers:
            continue   # reported by check_doc_schema; validating with a string would crash
        else:
            out[k] = copy.deepcopy(v)
    for k, bound in (("exclusiveMinimum", "minimum"), ("exclusiveMaximum", "maximum")):
        if out.get(k) is True and bound in out:
            out[k] = out.pop(bound)
        elif out.get(k) is False:
            del out[k]
    if strict and "properties" in out and "additionalProperties" not in out:
        out["additionalProperties"] = False
    if s.get("nullable") and isinstance(out.get("type"), str):
        # OpenAPI 3.0.3: nullable adds null to the type, nothing more (enum,
        # allOf, oneOf... still apply to a null).
        out["type"] = [out["type"], "null"]
    return discriminate(s, out)


def load_spec(path):
    with open(path) as f:
        spec = yaml.safe_load(f)
    SPEC.clear()
    SPEC.update(spec)
    if not str(spec.get("openapi", "")).startswith("3.0"):
        DOC_ERRORS.append("openapi: expected a 3.0.x document")
    return spec


def resolve(spec, obj):
    """Follow a $ref to a components entry (responses, requestBodies...)."""
    seen = 0
    while isinstance(obj, dict) and "$ref" in obj:
        ref = obj["$ref"]
        if not ref.startswith("#/"):
            raise KeyError("only local references are supported: %s" % ref)
        node = spec
        for part in ref[2:].split("/"):
            node = node[part.replace("~1", "/").replace("~0", "~")]
        obj = node
        seen += 1
        if seen > 20:
            raise KeyError("reference loop at %s" % ref)
    return obj


class Checker:
    def __init__(self, spec):
        self.spec = spec
        schemas = spec.get("components", {}).get("schemas", {})
        # Two translated copies of the document's schemas: strict (answers) and as written (requests).
        self.roots = {}
        for strict in (True, False):
            root = {"components": {"schemas": {
                name: translate(s, strict, "#/components/schemas/" + name) for name, s in schemas.items()}}}
            self.roots[strict] = root

    def validate(self, schema, instance, strict, where):
        root = self.roots[strict]
        sch = translate(schema, strict, where)
        resolver = jsonschema.RefResolver(base_uri="", referrer=root)
        v = jsonschema.Draft7Validator(sch, resolver=resolver)
        errs = sorted(v.iter_errors(instance), key=lambda e: list(e.absolute_path))
        out = []
        for e in errs[:8]:
            ptr = "/" + "/".join(str(p) for p in e.absolute_path)
            msg = e.message if len(e.message) < 300 else e.message[:300] + "..."
            # For oneOf failures, say why each branch failed (the useful part).
            if e.context:
                best = jsonschema.exceptions.best_match(e.context)
                msg += " [best branch: %s at /%s]" % (best.message[:200],
                                                       "/".join(str(p) for p in best.absolute_path))
            out.append("%s %s: %s" % (where, ptr, msg))
        return out


def media_base(ct):
    return (ct or "").split(";")[0].strip().lower()


def is_json(ct):
    b = media_base(ct)
    return b == "application/json" or b.endswith("+json")


def header_value(schema, text):
    """A header's text as the JSON value its (simple) schema describes."""
    t = (schema or {}).get("type")
    try:
        if t == "integer":
            return int(text)
        if t == "number":
            return float(text)
    except ValueError:
        pass
    return text


def check_headers(chk, ex, op, response, where):
    """Recorded response headers documented and valid; request headers documented."""
    spec = chk.spec
    fails = []
    documented = {k.lower(): resolve(spec, v) for k, v in (response.get("headers") or {}).items()}
    for name, value in sorted((ex.get("headers") or {}).items()):
        h = documented.get(name.lower())
        if name.lower() not in RESPONSE_HEADERS:
            continue
        if h is None:
            fails.append("%s: header %s is not documented for this response" % (where, name))
            continue
        schema = h.get("schema") or {}
        fails += chk.validate(schema, header_value(schema, value), True, "%s header %s" % (where, name))
    if op is None:
        return fails
    params = [resolve(spec, p) for p in (op.get("parameters") or [])]
    header_params = {p.get("name", "").lower() for p in params if p.get("in") == "header"}
    security = op.get("security", spec.get("security", []))
    schemes = spec.get("components", {}).get("securitySchemes", {})
    credential_headers = set()
    for requirement in security:
        for sname in requirement:
            sch = resolve(spec, schemes.get(sname, {}))
            if sch.get("type") == "http":
                credential_headers.add("authorization")
            elif sch.get("type") == "apiKey" and sch.get("in") == "header":
                credential_headers.add(sch.get("name", "").lower())
    for name in ex.get("request_headers") or []:
        n = name.lower()
        if n in CREDENTIAL_HEADERS:
            if n not in credential_headers:
                fails.append("%s: request header %s is a credential no security requirement of "
                             "the operation names" % (where, name))
        elif n not in ("content-type", "accept") and n not in header_params:
            # Content-Type and Accept are described by the media types of the
            # request body and the responses (OpenAPI 3.0 ignores them as
            # header parameters).
            fails.append("%s: request header %s is not a documented parameter" % (where, name))
    open_op = security == [] or {} in security
    sent_key = any(n.lower() in CREDENTIAL_HEADERS for n in ex.get("request_headers") or [])
    if str(ex["status"]) == "401" and open_op:
        fails.append("%s: a 401 from an operation whose security is empty" % where)
    if ex.get("keyed") and not sent_key and str(ex["status"]) != "401" and not open_op:
        fails.append("%s: answered without the key, but the operation documents security %s"
                     % (where, security))
    return fails


def find_path(paths, path):
    """The documented path template matching path ("/v1/jobs/{id}"), and its item."""
    if path in paths:
        return path, paths[path]
    segs = path.split("/")
    for tmpl, item in paths.items():
        t = tmpl.split("/")
        if len(t) == len(segs) and all(a == b or (a.startswith("{") and a.endswith("}") and b)
                                       for a, b in zip(t, segs)):
            return tmpl, item
    return path, None


def check_exchange(chk, ex, exercised):
    spec = chk.spec
    name = ex.get("name", "?")
    method = ex["method"].lower()
    path = ex["path"].split("?")[0]
    status = str(ex["status"])
    ct = ex.get("content_type")
    fails = []
    paths = spec.get("paths", {})
    path, item = find_path(paths, path)
    response = None
    op = None
    if item is None:
        if status != "404":
            return ["%s: %s %s answered %s but the path is not in openapi.yaml" % (name, ex["method"], path, status)]
        response = resolve(spec, spec["components"]["responses"]["NotFound"])
    elif method not in item:
        if status != "405":
            return ["%s: %s %s answered %s but the method is not documented" % (name, ex["method"], path, status)]
        response = resolve(spec, spec["components"]["responses"]["MethodNotAllowed"])
        documented = sorted(m.upper() for m in item if m in METHODS)
        allow = ex.get("allow")
        if allow is None:
            fails.append("%s: 405 without an Allow header" % name)
        else:
            got = sorted(m.strip().upper() for m in allow.split(",")
                         if m.strip() and m.strip().upper() not in ("HEAD", "OPTIONS"))
            if got != documented:
                fails.append("%s: Allow %r but openapi.yaml documents %s for %s" % (name, allow, documented, path))
    else:
        op = item[method]
        exercised.add((path, method))
        responses = op.get("responses", {})
        if status in responses:
            response = resolve(spec, responses[status])
        elif "default" in responses:
            response = resolve(spec, responses["default"])
        else:
            return ["%s: %s %s answered %s, which openapi.yaml does not document (documented: %s)"
                    % (name, ex["method"], path, status, ", ".join(sorted(responses)))]
    where = "%s (%s %s %s)" % (name, ex["method"], path, status)
    fails += check_headers(chk, ex, op, response, where)
    content = response.get("content")
    body = ex.get("body") or ""
    if not content:
        if body:
            fails.append("%s: a body of %d bytes where none is documented" % (where, len(body)))
    else:
        base = media_base(ct)
        media = None
        for k, v in content.items():
            if media_base(k) == base:
                media = v
        if media is None:
            fails.append("%s: Content-Type %r, documented: %s" % (where, ct, ", ".join(content)))
        else:
            schema = media.get("schema")
            if schema is not None:
                if is_json(ct):
                    try:
                        inst = json.loads(body)
                    except ValueError as e:
                        fails.append("%s: body is not JSON: %s" % (where, e))
                        inst = None
                    else:
                        fails += chk.validate(schema, inst, True, where + " response")
                        if base == "application/problem+json" and isinstance(inst, dict) \
                                and inst.get("status") != ex["status"]:
                            fails.append("%s: problem status %r differs from the HTTP status"
                                         % (where, inst.get("status")))
                else:
                    fails += chk.validate(schema, body, True, where + " response")
    if ex.get("validate_request") and status == "200" and is_json(ct):
        # Every answer echoes the model and frame it was computed for.
        try:
            req, ans = json.loads(ex.get("request") or ""), json.loads(body)
        except ValueError:
            req = ans = None
        if isinstance(req, dict) and isinstance(ans, dict):
            if "frame" in req and ans.get("frame") != req["frame"]:
                fails.append("%s: answer frame %r, request frame %r" % (where, ans.get("frame"), req["frame"]))
            rm, am = req.get("model"), ans.get("model")
            if isinstance(rm, dict):
                for k, v in rm.items():
                    if not isinstance(am, dict) or am.get(k) != v:
                        fails.append("%s: answer model.%s %r, request %r"
                                     % (where, k, am.get(k) if isinstance(am, dict) else None, v))
    if ex.get("request_invalid") and op is not None:
        # The daemon refused it (422) for a reason the request schema expresses.
        rb = resolve(spec, op.get("requestBody", {}))
        media = (rb.get("content") or {}).get("application/json")
        try:
            inst = json.loads(ex.get("request") or "")
        except ValueError:
            inst = None
        if media is not None and inst is not None and not chk.validate(media["schema"], inst, False, where):
            fails.append("%s: the daemon refused this request but the documented request schema "
                         "accepts it" % where)
    if ex.get("validate_request"):
        if op is None:
            fails.append("%s: validate_request on an undocumented operation" % where)
        else:
            rb = resolve(spec, op.get("requestBody", {}))
            rc = rb.get("content", {})
            rct = media_base(ex.get("request_content_type"))
            media = None
            for k, v in rc.items():
                if media_base(k) == rct:
                    media = v
            if media is None:
                fails.append("%s: request Content-Type %r not documented" % (where, rct))
            else:
                try:
                    inst = json.loads(ex.get("request") or "")
                except ValueError as e:
                    fails.append("%s: request is not JSON: %s" % (where, e))
                else:
                    fails += chk.validate(media["schema"], inst, False, where + " request")
    return fails


def check_examples(chk):
    """Every example of the document validates against its schema: media-type
    example/examples (responses strictly), parameter and header examples, and
    the example of every schema met (validated as written)."""
    spec = chk.spec
    fails = []

    def media_examples(media, strict, where):
        schema = media.get("schema")
        if schema is None:
            return
        cases = []
        if "example" in media:
            cases.append(("example", media["example"]))
        for ename, e in (media.get("examples") or {}).items():
            e = resolve(spec, e)
            if "value" in e:
                cases.append(("examples/" + ename, e["value"]))
        for label, value in cases:
            fails.extend(chk.validate(schema, value, strict, "%s %s" % (where, label)))

    def param_like(obj, where):
        obj = resolve(spec, obj)
        schema = obj.get("schema")
        if schema is not None and "example" in obj:
            fails.extend(chk.validate(schema, obj["example"], False, where + " example"))
        for ct, media in (obj.get("content") or {}).items():
            media_examples(media, False, "%s %s" % (where, ct))

    for pname, item in spec.get("paths", {}).items():
        for m, op in item.items():
            if m not in METHODS:
                continue
            for i, prm in enumerate((op.get("parameters") or [])):
                param_like(prm, "%s %s parameter %d" % (m, pname, i))
            rb = resolve(spec, op.get("requestBody", {}))
            for ct, media in (rb.get("content") or {}).items():
                media_examples(media, False, "%s %s request %s" % (m, pname, ct))
            for st, resp in op.get("responses", {}).items():
                resp = resolve(spec, resp)
                for ct, media in (resp.get("content") or {}).items():
                    media_examples(media, is_json(ct), "%s %s %s %s" % (m, pname, st, ct))
                for hname, h in (resp.get("headers") or {}).items():
                    param_like(h, "%s %s %s header %s" % (m, pname, st, hname))
    comps = spec.get("components", {})
    for kind in ("parameters", "headers"):
        for n, obj in (comps.get(kind) or {}).items():
            param_like(obj, "components/%s/%s" % (kind, n))
    for where, schema in sorted(SCHEMA_EXAMPLES.items()):
        fails.extend(chk.validate(schema, schema["example"], False, where + " example"))
    return ["example: " + f for f in fails]


def truncate(v):
    """Arrays longer than 4 cut to 4 (keeps every documented minItems) so mutations stay cheap."""
    if isinstance(v, dict):
        return {k: truncate(x) for k, x in v.items()}
    if isinstance(v, list):
        return [truncate(x) for x in v[:4]]
    return v


def member_paths(v, path=()):
    """Every object member and first list element below v, as paths of keys and indices."""
    if isinstance(v, dict):
        for k, x in v.items():
            yield path + (k,)
            yield from member_paths(x, path + (k,))
    elif isinstance(v, list) and v:
        yield path + (0,)
        yield from member_paths(v[0], path + (0,))


def at(v, path):
    for p in path:
        v = v[p]
    return v


def wrong_value(v):
    """A value of a JSON type other than v's (for null: an object no typed
    member accepts, since strings, numbers and arrays refuse it and closed
    objects refuse its member)."""
    if v is None:
        return {"wrong-type": [12345]}
    return 12345 if isinstance(v, str) else "wrong-type"


def free_form(spec, schema, path):
    """True when path (keys and indices) leads into a part of schema documented
    as any JSON (an object with additionalProperties: true and no properties,
    or {}): e.g. a job's copy of the request, or an item's answer."""
    s = schema
    for p in path:
        s = resolve(spec, s) if isinstance(s, dict) else s
        if not isinstance(s, dict):
            return False
        if s == {} or (s.get("additionalProperties") is True and "properties" not in s):
            return True
        if isinstance(p, int) and "items" in s:
            s = s["items"]
        elif isinstance(p, str) and p in (s.get("properties") or {}):
            s = s["properties"][p]
        else:
            return False
    s = resolve(spec, s) if isinstance(s, dict) else s
    return isinstance(s, dict) and (s == {} or (s.get("additionalProperties") is True
                                                and "properties" not in s))


def check_mutations(chk, exchanges):
    """Every member of every 200 answer is typed by the document: given a value of
    another type, the answer must fail.  Each distinct member path (list indices
    folded) is tried once, in the first answer that has it.  Also returns, as
    notes, top-level members present in every answer of an operation but not
    required (candidates for `required`)."""
    fails, seen = [], set()
    presence = {}
    for ex in exchanges:
        if str(ex["status"]) != "200" or not is_json(ex.get("content_type")):
            continue
        tmpl, item = find_path(chk.spec["paths"], ex["path"].split("?")[0])
        op = resolve(chk.spec, item[ex["method"].lower()])
        media = None
        for k, m in resolve(chk.spec, op["responses"]["200"])["content"].items():
            if media_base(k) == media_base(ex.get("content_type")):
                media = m
        body = truncate(json.loads(ex["body"]))
        key = (ex["method"], tmpl)
        presence.setdefault(key, []).append(set(body) if isinstance(body, dict) else set())
        for path in member_paths(body):
            folded = (key, tuple("[]" if isinstance(p, int) else p for p in path))
            if folded in seen:
                continue
            seen.add(folded)
            if free_form(chk.spec, media["schema"], path[:-1]):
                continue
            mutated = copy.deepcopy(body)
            parent = at(mutated, path[:-1])
            parent[path[-1]] = wrong_value(parent[path[-1]])
            if not chk.validate(media["schema"], mutated, True, "mutation"):
                fails.append("%s (%s %s): /%s accepts a value of any type (undocumented type)"
                             % (ex["name"], ex["method"], ex["path"], "/".join(map(str, path))))
    notes = []
    for (method, path), sets in presence.items():
        always = set.intersection(*sets) if sets else set()
        op = chk.spec["paths"][path][method.lower()]
        media = list(resolve(chk.spec, op["responses"]["200"])["content"].values())[0]
        sch = resolve(chk.spec, media["schema"])
        req = set(sch.get("required", []))
        for m in sorted(always - req):
            notes.append("note: %s %s: member %r is in every recorded answer but not required"
                         % (method, path, m))
    return fails, notes


def main(argv):
    partial = len(argv) > 1 and argv[1] == "--partial"
    if partial:
        argv = argv[:1] + argv[2:]
    if len(argv) != 3:
        sys.stderr.write("usage: openapi_validate.py OPENAPI_YAML EXCHANGE_DIR\n")
        return 2
    spec = load_spec(argv[1])
    chk = Checker(spec)
    # Every schema of the document is checked for 3.0 mistakes, used or not.
    for name, item in spec.get("paths", {}).items():
        for m, op in item.items():
            if m not in METHODS:
                continue
            for st, resp in op.get("responses", {}).items():
                for ct, media in (resolve(spec, resp).get("content") or {}).items():
                    translate(media.get("schema", {}), True, "%s %s %s %s" % (m, name, st, ct))
            for ct, media in (resolve(spec, op.get("requestBody", {})).get("content") or {}).items():
                translate(media.get("schema", {}), False, "%s %s request %s" % (m, name, ct))
    # Every $ref resolves, and every component schema is used somewhere.
    refs = []

    def walk(node):
        if isinstance(node, dict):
            if isinstance(node.get("$ref"), str):
                refs.append(node["$ref"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)
    walk(spec)
    for ref in sorted(set(refs)):
        try:
            resolve(spec, {"$ref": ref})
        except (KeyError, TypeError):
            DOC_ERRORS.append("unresolvable $ref %s" % ref)
    for name in spec.get("components", {}).get("schemas", {}):
        if "#/components/schemas/" + name not in refs:
            print("openapi: note: component schema %s is not referenced" % name)
    fails = sorted(set(DOC_ERRORS))
    DOC_ERRORS.clear()
    fails += check_examples(chk)
    exercised = set()
    files = sorted(f for f in os.listdir(argv[2]) if f.endswith(".json"))
    if not files:
        fails.append("no exchanges recorded in %s" % argv[2])
    for f in files:
        with open(os.path.join(argv[2], f)) as fh:
            ex = json.load(fh)
        fails += check_exchange(chk, ex, exercised)
    if not partial:
        exchanges = []
        for f in files:
            with open(os.path.join(argv[2], f)) as fh:
                exchanges.append(json.load(fh))
        mfails, notes = check_mutations(chk, exchanges)
        fails += mfails
        for n in notes:
            print("openapi: " + n)
    fails += sorted(set(DOC_ERRORS))
    for name, item in spec.get("paths", {}).items():
        for m in item:
            if not partial and m in METHODS and (name, m) not in exercised:
                fails.append("%s %s is documented but no exchange exercised it" % (m.upper(), name))
    for line in fails:
        print("openapi: " + line)
    print("openapi: %d exchanges checked, %d operations exercised, %d failures"
          % (len(files), len(exercised), len(fails)))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
