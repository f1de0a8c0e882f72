#!/usr/bin/env python3
"""The API against its contract, server/openapi.json:

    python3 tests/openapi_test.py WETSWEEP_BINARY SOURCE_DIR

1. The document: OpenAPI 3.1, every schema valid JSON Schema 2020-12, every $ref resolves.
2. The route table of server/routes.cpp and the document's paths name the same (method, path)
   pairs; a route missing from the document fails, named.
3. A real daemon (`wetsweep serve` on a free port, with a token and a tiny web directory) gets a
   tiny study that completes in seconds; then every route is called, for its answers and for
   its errors (400, 401, 404, 405, 409, 411, 413, 415, 422), and each real answer is validated
   against the document: its status must be documented for that operation, its Content-Type
   too, its required headers present, its body valid for the documented schema. Every
   operation must have been called.

Response objects may have fields the document does not list (other work adds them); each is
printed as a note naming it, and OPENAPI_STRICT=1 makes the notes failures. Needs Debian's
python3-jsonschema (scripts/setup.sh installs it).
"""
import http.client
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

from jsonschema import Draft202012Validator
from jsonschema.exceptions import SchemaError, best_match

BIN, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
DOC_PATH = os.path.join(SRC, "server", "openapi.json")
ROUTES_PATH = os.path.join(SRC, "server", "routes.cpp")
STRICT = os.environ.get("OPENAPI_STRICT") == "1"
TOKEN = "openapi-test-token"
STATIC_PATHS = {"/", "/web/{path}", "/{path}"}  # served from the web directory, not the route table
OPERATIONS = ("get", "put", "post", "delete", "options", "head", "patch", "trace")

failures, notes = [], set()


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg, flush=True)


with open(DOC_PATH) as f:
    doc = json.load(f)


def pointer_escape(s):
    return s.replace("~", "~0").replace("/", "~1")


def resolve(ref):
    node = doc
    for part in ref.lstrip("#/").split("/"):
        part = part.replace("~1", "/").replace("~0", "~")
        node = node[part]
    return node


# ---- 1. the document itself ----
if not str(doc.get("openapi", "")).startswith("3.1"):
    fail(f"server/openapi.json: openapi is {doc.get('openapi')!r}, not 3.1.x")
for name, schema in doc.get("components", {}).get("schemas", {}).items():
    try:
        Draft202012Validator.check_schema(schema)
    except SchemaError as e:
        fail(f"server/openapi.json: components.schemas.{name} is not valid JSON Schema 2020-12: {e.message}")


def check_refs(node, where):
    if isinstance(node, dict):
        if "$ref" in node:
            try:
                resolve(node["$ref"])
            except (KeyError, IndexError, TypeError):
                fail(f"server/openapi.json: {where}: $ref {node['$ref']} does not resolve")
        for k, v in node.items():
            check_refs(v, f"{where}.{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            check_refs(v, f"{where}[{i}]")


check_refs(doc, "(root)")
for path, item in doc["paths"].items():
    for method, op in item.items():
        if method in OPERATIONS and not op.get("responses"):
            fail(f"server/openapi.json: {method.upper()} {path} documents no response")

# ---- 2. the route table against the document's paths ----
with open(ROUTES_PATH) as f:
    routes_src = f.read()
table = re.search(r"static const std::vector<Route> table = \{(.*?)\n\s*\};", routes_src, re.S)
routes = {}
if table:
    for pattern, methods in re.findall(r'\{"(/[^"]*)",\s*\{((?:\s*\{"[A-Z]+",\s*\w+\},?)+)\s*\}(?:,\s*\w+)?\}', table.group(1)):
        routes[pattern] = set(re.findall(r'"([A-Z]+)"', methods))
if not routes:
    fail("found no route in server/routes.cpp's table (has its format changed? update tests/openapi_test.py)")
elif table:
    for line in re.findall(r'\{"(/[^"]*)"', table.group(1)):
        if line not in routes:
            fail(f"route {line} of server/routes.cpp's table could not be read by tests/openapi_test.py (its format?)")
for pattern, methods in sorted(routes.items()):
    for m in sorted(methods):
        if m.lower() not in doc["paths"].get(pattern, {}):
            fail(f"route {m} {pattern} of server/routes.cpp is missing from server/openapi.json "
                 f"(add paths[\"{pattern}\"].{m.lower()})")
for path, item in doc["paths"].items():
    for method in item:
        if method in OPERATIONS and path not in STATIC_PATHS and method.upper() not in routes.get(path, set()):
            fail(f"server/openapi.json documents {method.upper()} {path}, which server/routes.cpp does not route")

# ---- validation of one answer ----
seen = {}  # (METHOD, path template) -> statuses answered


def validate(pointer, instance):
    root = dict(doc)
    root["$ref"] = pointer
    return sorted(Draft202012Validator(root).iter_errors(instance), key=lambda e: list(e.absolute_path))


def deref(schema):
    while isinstance(schema, dict) and "$ref" in schema and len(schema) == 1:
        schema = resolve(schema["$ref"])
    return schema


def described(schema):
    """(property name -> [subschemas], [item subschemas], whether properties are listed at all)."""
    schema = deref(schema)
    props, items, listed = {}, [], False
    if not isinstance(schema, dict):
        return props, items, listed
    subs = [schema.get("$ref")] if "$ref" in schema else []
    parts = [resolve(r) for r in subs] + schema.get("allOf", []) + schema.get("anyOf", []) + schema.get("oneOf", [])
    for s in parts:
        p, i, l = described(s)
        for k, v in p.items():
            props.setdefault(k, []).extend(v)
        items += i
        listed = listed or l
    for k, v in schema.get("properties", {}).items():
        props.setdefault(k, []).append(v)
        listed = True
    if "items" in schema:
        items.append(schema["items"])
    items += schema.get("prefixItems", [])
    return props, items, listed


def undocumented(schema, instance, where):
    props, items, listed = described(schema)
    if isinstance(instance, dict) and listed:
        for k, v in instance.items():
            if k not in props:
                yield f"{where}{k}"
            else:
                for s in props[k]:
                    yield from undocumented(s, v, f"{where}{k}.")
    elif isinstance(instance, list) and items:
        for v in instance[:20]:
            for s in items:
                yield from undocumented(s, v, where.rstrip(".") + "[].")


def check(method, template, status, headers, body):
    """Validates one real answer against the document; template None: a path no route has."""
    seen.setdefault((method, template), set()).add(status)
    where = f"{method} {template or '(no route)'} -> {status}"
    item = doc["paths"].get(template, {}) if template else {}
    op = item.get(method.lower())
    if op is None:
        generic = {405: "MethodNotAllowed", 404: "NotFound"}.get(status)
        if not generic:
            fail(f"{where}: the document has no {method} operation on {template} for this answer")
            return
        pointer = f"#/components/responses/{generic}"
    else:
        if str(status) not in op["responses"]:
            fail(f"{where}: status {status} is not documented for {method} {template} "
                 f"(documented: {', '.join(sorted(op['responses']))}); body {body[:200]!r}")
            return
        pointer = f"#/paths/{pointer_escape(template)}/{method.lower()}/responses/{status}"
    resp = resolve(pointer)
    if "$ref" in resp:
        pointer = resp["$ref"]
        resp = resolve(pointer)
    for name, h in resp.get("headers", {}).items():
        hp = f"{pointer}/headers/{pointer_escape(name)}"
        if "$ref" in h:
            hp = h["$ref"]
            h = resolve(hp)
        value = headers.get(name.lower())
        if value is None:
            if h.get("required"):
                fail(f"{where}: header {name} is missing")
            continue
        for e in validate(hp + "/schema", value):
            fail(f"{where}: header {name}: {e.message}")
    content = resp.get("content")
    if not content:
        if body and method != "HEAD":
            fail(f"{where}: a body where the document says none")
        return
    ctype = headers.get("content-type", "").split(";")[0].strip()
    media = ctype if ctype in content else ("*/*" if "*/*" in content else None)
    if media is None:
        fail(f"{where}: Content-Type {ctype!r} is not documented (documented: {', '.join(content)})")
        return
    if "schema" not in content[media]:
        return
    sp = f"{pointer}/content/{pointer_escape(media)}/schema"
    try:
        instance = json.loads(body) if media == "application/json" else body.decode("utf-8", "replace")
    except ValueError as e:
        fail(f"{where}: the body is not JSON ({e}): {body[:200]!r}")
        return
    for e in validate(sp, instance):
        if e.context:  # anyOf, oneOf: the closest branch's own error names the field (not "is not null")
            ctx = [c for c in e.context if not (c.validator == "type" and c.validator_value == "null")]
            e = best_match(ctx or e.context)
        at = ".".join(str(p) for p in e.absolute_path) or "(body)"
        msg = e.message if len(e.message) <= 300 else e.message[:300] + "..."
        fail(f"{where}: {at}: {msg} (schema: {'/'.join(str(p) for p in e.absolute_schema_path)})")
    for field in undocumented(resolve(sp), instance, ""):
        msg = f"{method} {template} {status}: field '{field}' is in the answer but not in server/openapi.json"
        if msg not in notes:
            notes.add(msg)
            print(("FAIL (strict): " if STRICT else "note: ") + msg, flush=True)


# ---- 3. a real daemon ----
tmp = tempfile.mkdtemp(prefix="wetsweep-openapi-")
web = os.path.join(tmp, "web")
os.makedirs(web)
with open(os.path.join(web, "index.html"), "w") as f:
    f.write("<!doctype html><title>wetsweep</title>\n")
with open(os.path.join(web, "app.js"), "w") as f:
    f.write("console.log('wetsweep');\n")
log_path = os.path.join(tmp, "daemon.log")
log = open(log_path, "w")
daemon = subprocess.Popen([BIN, "serve", "--db", os.path.join(tmp, "w.db"), "--port", "0", "--workers", "2",
                           "--token", TOKEN, "--web", web], stdout=log, stderr=subprocess.STDOUT)
port = None


def stop_daemon():
    if daemon.poll() is None:
        daemon.send_signal(signal.SIGTERM)
        try:
            daemon.wait(30)
        except subprocess.TimeoutExpired:
            daemon.kill()
            daemon.wait()


def request(method, path, template, body=None, headers=None, token=True):
    h = dict(headers or {})
    if token:
        h["Authorization"] = "Bearer " + TOKEN
    if isinstance(body, str):
        body = body.encode()
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    conn.request(method, path, body=body, headers=h)
    r = conn.getresponse()
    data = r.read()
    hdrs = {k.lower(): v for k, v in r.getheaders()}
    conn.close()
    check(method, template, r.status, hdrs, data)
    return r.status, hdrs, data


def raw(text, method, template):
    """What http.client will not send (a POST without Content-Length); answer read to the close."""
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.sendall(text.encode())
    data = b""
    while True:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
        head_end = data.find(b"\r\n\r\n")
        if head_end >= 0:
            m = re.search(rb"(?im)^content-length:\s*(\d+)", data[:head_end])
            if m and len(data) >= head_end + 4 + int(m.group(1)):
                break
    s.close()
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1])
    hdrs = {}
    for line in lines[1:]:
        k, _, v = line.partition(":")
        hdrs[k.strip().lower()] = v.strip()
    check(method, template, status, hdrs, body)
    return status


def expect(what, got, want):
    if got != want:
        fail(f"{what}: expected {want}, got {got}")


def tiny(name, seed=3):
    return json.dumps({"name": name, "grid": {"L": 6, "h": 2, "E_cb": 0.375, "s_cb": 0.0625},
                       "protocol": {"t_max": 100, "tolerance": 0.3, "batch": 2, "seed": seed, "max_runs": 4}})


try:
    deadline = time.time() + 30
    while port is None and time.time() < deadline:
        if daemon.poll() is not None:
            break
        with open(log_path) as f:
            m = re.search(r"on http://127\.0\.0\.1:(\d+)", f.read())
        if m:
            port = int(m.group(1))
        else:
            time.sleep(0.1)
    if port is None:
        with open(log_path) as f:
            sys.exit("FAIL: the daemon did not start:\n" + f.read())
    J = {"Content-Type": "application/json"}

    st, _, body = request("GET", "/api/openapi.json", "/api/openapi.json")
    expect("GET /api/openapi.json", st, 200)
    if st == 200 and json.loads(body) != doc:
        fail("GET /api/openapi.json differs from server/openapi.json (the binary is older than the file: rebuild)")
    request("GET", "/api/studies", "/api/studies", token=False)  # 401
    expect("GET /healthz", request("GET", "/healthz", "/healthz")[0], 200)
    expect("GET /metrics", request("GET", "/metrics", "/metrics")[0], 200)

    # Submissions: created, replayed, conflicting, refused in every way.
    st, _, body = request("POST", "/api/studies", "/api/studies", tiny("openapi-a"), dict(J, **{"Idempotency-Key": "oa-1"}))
    expect("POST tiny study", st, 201)
    a = json.loads(body)["id"]
    expect("POST the same again", request("POST", "/api/studies", "/api/studies", tiny("openapi-a"),
                                          dict(J, **{"Idempotency-Key": "oa-1"}))[0], 200)
    expect("POST another body, same key", request("POST", "/api/studies", "/api/studies", tiny("openapi-a", 4),
                                                   dict(J, **{"Idempotency-Key": "oa-1"}))[0], 422)
    expect("POST invalid spec", request("POST", "/api/studies", "/api/studies", '{"name": 3}', J)[0], 422)
    expect("POST malformed JSON", request("POST", "/api/studies", "/api/studies", "{", J)[0], 400)
    expect("POST bad key", request("POST", "/api/studies", "/api/studies", tiny("x"), dict(J, **{"Idempotency-Key": "a b"}))[0], 400)
    expect("POST text/plain", request("POST", "/api/studies", "/api/studies", tiny("x"), {"Content-Type": "text/plain"})[0], 415)
    # The server answers 413 before reading the body; should it reset the connection before
    # the answer is read, the request is sent again.
    for attempt in range(3):
        try:
            expect("POST above the limit", request("POST", "/api/studies", "/api/studies", " " * (1 << 20) + tiny("x"), J)[0], 413)
            break
        except (ConnectionError, http.client.HTTPException) as e:
            if attempt == 2:
                fail(f"POST above the limit: no answer in 3 attempts ({e})")
    expect("POST without a token", request("POST", "/api/studies", "/api/studies", tiny("x"), J, token=False)[0], 401)
    expect("POST without Content-Length",
           raw(f"POST /api/studies HTTP/1.1\r\nHost: localhost\r\nAuthorization: Bearer {TOKEN}\r\n"
               "Content-Type: application/json\r\nConnection: close\r\n\r\n", "POST", "/api/studies"), 411)

    st, _, body = request("POST", "/api/studies", "/api/studies", tiny("openapi-b", 5), J)
    expect("POST a second study", st, 201)
    b = json.loads(body)["id"]
    st, _, body = request("PATCH", f"/api/studies/{b}", "/api/studies/{id}", '{"priority": 50}', J)
    expect("PATCH the second's priority", st, 200)
    expect("the second's new priority", json.loads(body)["priority"], 50)
    expect("PATCH a bad priority", request("PATCH", f"/api/studies/{b}", "/api/studies/{id}", '{"priority": 0}', J)[0], 422)
    expect("PATCH malformed JSON", request("PATCH", f"/api/studies/{b}", "/api/studies/{id}", "{", J)[0], 400)
    expect("PATCH text/plain", request("PATCH", f"/api/studies/{b}", "/api/studies/{id}", '{"priority": 5}',
                                       {"Content-Type": "text/plain"})[0], 415)
    expect("PATCH an unknown study", request("PATCH", "/api/studies/999999", "/api/studies/{id}", '{"priority": 5}', J)[0], 404)
    expect("DELETE the second", request("DELETE", f"/api/studies/{b}", "/api/studies/{id}")[0], 202)
    expect("DELETE an unknown study", request("DELETE", "/api/studies/999999", "/api/studies/{id}")[0], 404)
    expect("DELETE a malformed id", request("DELETE", "/api/studies/abc", "/api/studies/{id}")[0], 400)

    # The tiny study completes (2 runs of 20 time units at L = 6).
    deadline = time.time() + 180
    status = None
    while time.time() < deadline:
        st, _, body = request("GET", f"/api/studies/{a}", "/api/studies/{id}")
        status = json.loads(body).get("status") if st == 200 else None
        if status in ("complete", "failed"):
            break
        time.sleep(0.5)
    expect("the tiny study's status", status, "complete")
    expect("DELETE a complete study", request("DELETE", f"/api/studies/{a}", "/api/studies/{id}")[0], 409)
    expect("PATCH a complete study", request("PATCH", f"/api/studies/{a}", "/api/studies/{id}", '{"priority": 5}', J)[0], 409)
    st, _, body = request("POST", f"/api/studies/{a}/retry", "/api/studies/{id}/retry")
    expect("POST retry of a complete study", st, 200)
    expect("what the retry did", json.loads(body)["retried"], {"was": "complete", "runs_requeued": 0, "points_reopened": 0})
    expect("POST retry as curl -X POST sends it (no Content-Length)",
           raw(f"POST /api/studies/{a}/retry HTTP/1.1\r\nHost: localhost\r\nAuthorization: Bearer {TOKEN}\r\n"
               "Connection: close\r\n\r\n", "POST", "/api/studies/{id}/retry"), 200)
    expect("POST retry of a canceled study", request("POST", f"/api/studies/{b}/retry", "/api/studies/{id}/retry")[0], 409)
    expect("POST retry of an unknown study", request("POST", "/api/studies/999999/retry", "/api/studies/{id}/retry")[0], 404)
    expect("POST retry with a body", request("POST", f"/api/studies/{a}/retry", "/api/studies/{id}/retry", "{}", J)[0], 400)
    expect("POST retry without a token",
           request("POST", f"/api/studies/{a}/retry", "/api/studies/{id}/retry", token=False)[0], 401)

    expect("GET studies", request("GET", "/api/studies", "/api/studies")[0], 200)
    # Paginated: one study per page, walked by the next cursor, gives the whole list in order.
    whole = [x["id"] for x in json.loads(request("GET", "/api/studies", "/api/studies")[2])["studies"]]
    paged, after = [], 0
    for _ in range(len(whole) + 1):
        st, _, body = request("GET", f"/api/studies?limit=1&after={after}", "/api/studies")
        expect("GET studies, one page", st, 200)
        page = json.loads(body)
        paged += [x["id"] for x in page["studies"]]
        if page["next"] is None:
            break
        after = page["next"]
    if len(whole) < 2 or paged != whole:
        fail(f"GET studies page by page gave {paged}, the whole list {whole}")
    # Newest first: the first page with order=desc, the next ones with before=.
    paged, query = [], "order=desc&limit=1"
    for _ in range(len(whole) + 1):
        st, _, body = request("GET", f"/api/studies?{query}", "/api/studies")
        expect("GET studies, one page newest first", st, 200)
        page = json.loads(body)
        paged += [x["id"] for x in page["studies"]]
        if page["next"] is None:
            break
        query = f"limit=1&before={page['next']}"
    if paged != whole[::-1]:
        fail(f"GET studies newest first page by page gave {paged}, the whole list {whole}")
    expect("GET studies, limit 0", request("GET", "/api/studies?limit=0", "/api/studies")[0], 400)
    expect("GET studies, before=abc", request("GET", "/api/studies?before=abc", "/api/studies")[0], 400)
    expect("GET studies, before with after", request("GET", "/api/studies?before=5&after=1", "/api/studies")[0], 400)
    expect("GET study 0", request("GET", "/api/studies/0", "/api/studies/{id}")[0], 400)
    expect("GET unknown study", request("GET", "/api/studies/999999", "/api/studies/{id}")[0], 404)
    st, _, body = request("GET", f"/api/studies/{a}/points", "/api/studies/{id}/points")
    expect("GET points", st, 200)
    pid = json.loads(body)["points"][0]["id"]
    expect("GET points of unknown study", request("GET", "/api/studies/999999/points", "/api/studies/{id}/points")[0], 404)
    expect("GET points, bad id", request("GET", "/api/studies/x/points", "/api/studies/{id}/points")[0], 400)
    T = "/api/studies/{id}/points/{pid}"
    expect("GET point", request("GET", f"/api/studies/{a}/points/{pid}", T)[0], 200)
    expect("GET point of another study", request("GET", f"/api/studies/{b}/points/{pid}", T)[0], 404)
    expect("GET point, bad pid", request("GET", f"/api/studies/{a}/points/-1", T)[0], 400)
    st, _, body = request("GET", f"/api/studies/{a}/points/{pid}/runs", T + "/runs")
    expect("GET point runs", st, 200)
    runs = json.loads(body)["runs"]
    expect("GET runs of unknown point", request("GET", f"/api/studies/{a}/points/999999/runs", T + "/runs")[0], 404)
    expect("GET /api/points/{pid}", request("GET", f"/api/points/{pid}", "/api/points/{pid}")[0], 200)
    expect("GET /api/points/unknown", request("GET", "/api/points/999999", "/api/points/{pid}")[0], 404)
    expect("GET /api/points/{pid}/runs", request("GET", f"/api/points/{pid}/runs", "/api/points/{pid}/runs")[0], 200)
    expect("GET /api/points/q/runs", request("GET", "/api/points/q/runs", "/api/points/{pid}/runs")[0], 400)
    if not runs:
        fail("the tiny study's point has no runs")
    else:
        rid = runs[0]["id"]
        expect("GET run", request("GET", f"/api/runs/{rid}", "/api/runs/{rid}")[0], 200)
        expect("GET run with series", request("GET", f"/api/runs/{rid}?series=1", "/api/runs/{rid}")[0], 200)
        expect("GET run, bad series", request("GET", f"/api/runs/{rid}?series=maybe", "/api/runs/{rid}")[0], 400)
        expect("GET events of a run", request("GET", f"/api/events?run={rid}", "/api/events")[0], 200)
    expect("GET unknown run", request("GET", "/api/runs/999999", "/api/runs/{rid}")[0], 404)
    # A study with a location prior: its points' detail says each one's part (pilot, predicted).
    lprior = json.dumps({"name": "openapi-lprior", "grid": {"L": 6, "h": [2, 3, 4]},
                         "protocol": {"t_max": 100, "tolerance": 0.3, "batch": 2, "seed": 5, "max_runs": 4,
                                      "location_prior": "study"}})
    st, _, body = request("POST", "/api/studies", "/api/studies", lprior, J)
    expect("POST a study with a location prior", st, 201)
    if st == 201:
        c = json.loads(body)["id"]
        roles = []
        for q in json.loads(request("GET", f"/api/studies/{c}/points", "/api/studies/{id}/points")[2])["points"]:
            st, _, body = request("GET", f"/api/studies/{c}/points/{q['id']}", T)
            expect("GET point of a location-prior study", st, 200)
            if st == 200:
                lp = json.loads(body)["location_prior"]
                roles.append(lp["role"] if lp else None)
        if sorted(map(str, roles)) != ["pilot", "pilot", "predicted"]:
            fail(f"the location-prior study's points have roles {roles}, not two pilots and one predicted")
        request("DELETE", f"/api/studies/{c}", "/api/studies/{id}")

    st = request("GET", f"/api/studies/{a}/fit", "/api/studies/{id}/fit")[0]
    if st not in (200, 404):
        fail(f"GET /api/studies/{{id}}/fit of the tiny study: {st}, neither a fit nor no_fit")
    expect("GET fit of unknown study", request("GET", "/api/studies/999999/fit", "/api/studies/{id}/fit")[0], 404)
    st = request("GET", f"/api/fit?studies={a}", "/api/fit")[0]
    if st not in (200, 404):
        fail(f"GET /api/fit?studies= of the tiny study: {st}")
    expect("GET /api/fit without studies", request("GET", "/api/fit", "/api/fit")[0], 400)
    E = "/api/studies/{id}/export.csv"
    expect("GET export points", request("GET", f"/api/studies/{a}/export.csv?kind=points", E)[0], 200)
    expect("GET export runs", request("GET", f"/api/studies/{a}/export.csv?kind=runs", E)[0], 200)
    expect("GET export, bad kind", request("GET", f"/api/studies/{a}/export.csv?kind=x", E)[0], 400)
    expect("GET export, unknown study", request("GET", "/api/studies/999999/export.csv", E)[0], 404)
    expect("GET events", request("GET", "/api/events?after=0&limit=5", "/api/events")[0], 200)
    expect("GET events, bad limit", request("GET", "/api/events?limit=0", "/api/events")[0], 400)

    expect("GET /", request("GET", "/", "/")[0], 200)
    expect("GET /web/app.js", request("GET", "/web/app.js", "/web/{path}")[0], 200)
    expect("GET /web/missing.js", request("GET", "/web/missing.js", "/web/{path}")[0], 404)
    expect("GET /app.js", request("GET", "/app.js", "/{path}")[0], 200)
    expect("GET /missing.html", request("GET", "/missing.html", "/{path}")[0], 404)
    # An archive of this very store, imported back: everything matched, nothing added.
    arc = os.path.join(tmp, "w.wsa")
    subprocess.run([BIN, "export", "--archive", arc, "--db", os.path.join(tmp, "w.db")], check=True,
                   stdout=subprocess.DEVNULL)
    with open(arc, "rb") as f:
        arc_bytes = f.read()
    O = {"Content-Type": "application/octet-stream"}
    st, _, body = request("POST", "/api/import", "/api/import", arc_bytes, O)
    expect("POST /api/import of the store's own archive", st, 200)
    if st == 200 and json.loads(body)["runs"]["added"] != 0:
        fail(f"POST /api/import of the store's own archive added runs: {body[:200]!r}")
    expect("POST /api/import of garbage", request("POST", "/api/import", "/api/import", b"not an archive", O)[0], 422)
    expect("POST /api/import truncated", request("POST", "/api/import", "/api/import", arc_bytes[:len(arc_bytes) // 2], O)[0], 422)
    expect("POST /api/import empty", request("POST", "/api/import", "/api/import", b"", O)[0], 400)
    # issue 29: hand-made archives (tests/fuzz/archive_regressions), refused naming the field
    regress = os.path.join(SRC, "tests", "fuzz", "archive_regressions")
    for name, want in (("deep-series.wsa", 422), ("study-id-max.wsa", 422), ("version-number.wsa", 422),
                       ("claims-512MiB.wsa", 413)):
        with open(os.path.join(regress, name), "rb") as f:
            expect(f"POST /api/import of {name}", request("POST", "/api/import", "/api/import", f.read(), O)[0], want)
    expect("POST with two different Content-Length headers",
           raw(f"POST /api/studies HTTP/1.1\r\nHost: localhost\r\nAuthorization: Bearer {TOKEN}\r\n"
               "Content-Type: application/json\r\nContent-Length: 2\r\nContent-Length: 12\r\n\r\n{}",
               "POST", "/api/studies"), 400)
    expect("POST with Content-Length 2abc",
           raw(f"POST /api/studies HTTP/1.1\r\nHost: localhost\r\nAuthorization: Bearer {TOKEN}\r\n"
               "Content-Type: application/json\r\nContent-Length: 2abc\r\n\r\n{}", "POST", "/api/studies"), 400)
    expect("POST /api/import as JSON", request("POST", "/api/import", "/api/import", arc_bytes, J)[0], 415)
    expect("POST /api/import without a token", request("POST", "/api/import", "/api/import", arc_bytes, O, token=False)[0], 401)
    expect("GET / without a token", request("GET", "/", "/", token=False)[0], 401)
    expect("PUT /api/studies", request("PUT", "/api/studies", "/api/studies", "{}", J)[0], 405)
    expect("DELETE /api/runs/1", request("DELETE", "/api/runs/1", "/api/runs/{rid}")[0], 405)
    expect("GET /api/nothing", request("GET", "/api/nothing", None)[0], 404)
finally:
    stop_daemon()
    log.close()
    if failures:
        with open(log_path) as f:
            print("---- daemon log (last lines) ----\n" + "".join(f.readlines()[-20:]))
    shutil.rmtree(tmp, ignore_errors=True)

# ---- every operation and every route called ----
for path, item in doc["paths"].items():
    for method in item:
        if method in OPERATIONS and (method.upper(), path) not in seen:
            fail(f"{method.upper()} {path} is documented but this test never calls it (add a call)")
for pattern, methods in routes.items():
    for m in methods:
        if (m, pattern) not in seen:
            fail(f"route {m} {pattern} of server/routes.cpp is never called by this test (add a call)")
for (m, t), statuses in sorted(seen.items(), key=lambda kv: (str(kv[0][1]), kv[0][0])):
    print(f"called {m} {t or '(no route)'}: {', '.join(map(str, sorted(statuses)))}")
if STRICT and notes:
    failures.extend(sorted(notes))
print(f"{len(failures)} failure(s), {len(notes)} undocumented field(s)")
sys.exit(1 if failures else 0)
