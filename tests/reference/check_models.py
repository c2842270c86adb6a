"""Independent check of the model files (models/*.toml) and the invalid-model fixtures
(tests/invalid_models/*.toml), in Python, following docs/model-format.md.

Run: python3 tests/reference/check_models.py   (prints Markdown; exit 1 on any failure)

1. A small validator and assembler written from docs/model-format.md alone (tomllib, a
   recursive-descent expression parser, element-by-element assembly of M, C, K, K_r, C_r, B_u).
2. Every shipped model must validate, every parameter value must lie in [min, max], and the
   assembled matrices must equal the hand-derived ones of the reference scripts
   (quarter_car.py, half_car.py, mpv_pitch_plane.py, full_car.py) to 1e-12 relative.
3. Every fixture must produce exactly one error, whose message contains the fixture's
   `# expect:` text, and its `# at: LINE:COL` must point at the offending token.
"""
import sys

sys.dont_write_bytecode = True
import math
import os
import re
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))


class ModelError(Exception):
    pass


# ---------------------------------------------------------------- expressions

TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)?)|(?P<op>[-+*/^(),]))")
FUNCS = {"sqrt": 1, "abs": 1, "min": 2, "max": 2}
SIGNALS = {"x", "v", "a", "r", "deflection", "force", "contact"}


def tokenize(s):
    pos, out = 0, []
    s = s.rstrip()
    while pos < len(s):
        m = TOKEN.match(s, pos)
        if not m or m.end() == pos:
            raise ModelError(f"malformed expression {s!r}: unexpected character at {pos + 1}")
        kind = m.lastgroup
        out.append((kind, m.group(kind)))
        pos = m.end()
    out.append(("end", None))
    return out


def parse(s):
    toks = tokenize(s)
    i = 0

    def peek():
        return toks[i]

    def take(val=None):
        nonlocal i
        t = toks[i]
        if val is not None and t[1] != val:
            raise ModelError(f"malformed expression {s!r}: expected {val!r}, found {t[1]!r}")
        i += 1
        return t

    def expr():
        n = term()
        while peek()[1] in ("+", "-"):
            op = take()[1]
            n = (op, n, term())
        return n

    def term():
        n = unary()
        while peek()[1] in ("*", "/"):
            op = take()[1]
            n = (op, n, unary())
        return n

    def unary():
        if peek()[1] == "-":
            take()
            return ("neg", unary())
        if peek()[1] == "+":
            take()
            return unary()
        return power()

    def power():
        n = atom()
        if peek()[1] == "^":
            take()
            n = ("^", n, unary())
        return n

    def atom():
        kind, val = peek()
        if kind == "num":
            take()
            return ("num", float(val))
        if kind == "name":
            take()
            if peek()[1] == "(":
                take("(")
                if val in SIGNALS:
                    k2, arg = take()
                    if k2 != "name":
                        raise ModelError(f"malformed expression {s!r}: {val}() needs a name")
                    take(")")
                    return ("sig", val, arg)
                args = [] if peek()[1] == ")" else [expr()]
                while peek()[1] == ",":
                    take()
                    args.append(expr())
                take(")")
                if val == "pi" and not args:
                    return ("num", math.pi)
                if val not in FUNCS or FUNCS[val] != len(args):
                    raise ModelError(f"malformed expression {s!r}: unknown function {val}/{len(args)}")
                return ("call", val, args)
            if val == "pi":
                return ("num", math.pi)
            return ("name", val)
        if val == "(":
            take()
            n = expr()
            take(")")
            return n
        raise ModelError(f"malformed expression {s!r}: unexpected {val!r}")

    n = expr()
    if peek()[0] != "end":
        raise ModelError(f"malformed expression {s!r}: unexpected {peek()[1]!r}")
    return n


def eval_num(node, params):
    t = node[0]
    if t == "num":
        return node[1]
    if t == "name":
        if node[1] not in params:
            raise ModelError(f"unknown parameter '{node[1]}' in expression")
        return params[node[1]]
    if t == "neg":
        return -eval_num(node[1], params)
    if t == "call":
        a = [eval_num(x, params) for x in node[2]]
        return {"sqrt": lambda: math.sqrt(a[0]) if a[0] >= 0 else float("nan"), "abs": lambda: abs(a[0]),
                "min": lambda: min(a), "max": lambda: max(a)}[node[1]]()
    if t == "sig":
        raise ModelError("signals are only allowed in outputs")
    x, y = eval_num(node[1], params), eval_num(node[2], params)
    try:
        return {"+": x + y, "-": x - y, "*": x * y}[t] if t in "+-*" else (x / y if t == "/" else x ** y)
    except (ZeroDivisionError, OverflowError):
        return float("nan")


def value(v, params, what):
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ModelError(f"{what}: expected a number or an expression string")
    x = float(v) if not isinstance(v, str) else eval_num(parse(v), params)
    if not math.isfinite(x):
        raise ModelError(f"{what} is {x}: values must be finite")
    return x


# ---------------------------------------------------------------- validation and assembly

TOP = {"format_version", "id", "title", "source", "description", "dof_order", "parameters", "bodies",
       "roads", "springs", "dampers", "tyres", "actuators", "stops", "outputs", "gravity"}
KEYS = {"bodies": {"id", "mass", "pitch_inertia", "roll_inertia", "dofs", "points"},
        "roads": {"id", "x", "y"}, "springs": {"id", "from", "to", "k", "curve"},
        "dampers": {"id", "from", "to", "c", "rebound", "compression", "curve", "c_min", "c_max"},
        "tyres": {"id", "point", "road", "k", "c"}, "actuators": {"id", "from", "to", "max_force"},
        "stops": {"id", "from", "to", "compression_gap", "rebound_gap", "k", "c"}}


def curve_error(pts, what):
    """The first problem of a `curve = [[x, F], ...]` table (None when valid): at least two
    points of two finite numbers, x and F strictly increasing, a knot at exactly (0, 0)."""
    if len(pts) < 2:
        return f"{what} needs at least two points"
    prev = None
    for i, p in enumerate(pts, 1):
        if not isinstance(p, list) or len(p) != 2:
            return f"{what}: point {i} needs two numbers"
        x, f = float(p[0]), float(p[1])
        if not (np.isfinite(x) and np.isfinite(f)):
            return f"{what}: point {i} must be finite"
        if prev is not None and x <= prev[0]:
            return f"{what}: point {i}: sort the points by x"
        if prev is not None and f <= prev[1]:
            return f"{what}: point {i}: the force must increase"
        if x == 0 and f != 0:
            return f"{what}: the force at x = 0 must be 0"
        prev = (x, f)
    if not any(float(p[0]) == 0 for p in pts):
        return f"{what} does not pass through (0, 0) at a knot"
    return None
PARAM_KEYS = {"value", "unit", "label", "min", "max", "step"}


def load(path):
    """Returns a dict with the assembled mechanics, or raises ModelError listing every error found."""
    try:
        doc = tomllib.loads(Path(path).read_text())
    except tomllib.TOMLDecodeError as e:
        raise ModelError(f"TOML syntax error: {e}")
    # structure first (like a strict deserializer): unknown keys stop here
    errs = [f"unknown key '{k}'" for k in doc if k not in TOP]
    for sec, allowed in KEYS.items():
        for i, item in enumerate(doc.get(sec, [])):
            errs += [f"unknown key '{k}' in {sec}[{i}]" for k in item if k not in allowed]
    for name, p in doc.get("parameters", {}).items():
        errs += [f"unknown key '{k}' in parameter '{name}'" for k in p if k not in PARAM_KEYS]
    for k in ("format_version", "id", "title", "bodies", "roads"):
        if k not in doc:
            errs.append(f"missing required key '{k}'")
    if errs:
        raise ModelError("\n".join(errs))
    errs = []

    def guard(fn, *a):
        try:
            return fn(*a)
        except ModelError as e:
            errs.append(str(e))
            return None

    if doc["format_version"] != 1:
        errs.append(f"format_version {doc['format_version']} is not supported (this lab reads format_version 1)")
    if "gravity" in doc and not (np.isfinite(doc["gravity"]) and doc["gravity"] > 0):
        errs.append(f"gravity = {doc['gravity']}; it must be finite and > 0")
    if not re.fullmatch(r"[a-z0-9-]+", doc["id"]):
        errs.append(f"model id {doc['id']!r} must use [a-z0-9-]")
    params = {}
    for name, p in doc.get("parameters", {}).items():
        v = guard(value, p["value"], {}, f"parameter '{name}' value")
        if v is None:
            continue
        lo, hi = p.get("min", 0.0), p.get("max", 2 * v)
        if not (lo <= v <= hi):
            errs.append(f"parameter '{name}' value {v} is out of its range [{lo}, {hi}]")
        if "step" in p and not p["step"] > 0:
            errs.append(f"parameter '{name}': step must be > 0")
        params[name] = v

    # bodies, DOFs, points
    dofs, mass, bodies, points = [], [], {}, {}
    for b in doc["bodies"]:
        bid = b["id"]
        if bid in bodies:
            errs.append(f"duplicate body id '{bid}'")
            continue
        m = guard(value, b["mass"], params, f"body '{bid}' mass")
        if m is not None and not m > 0:
            errs.append(f"body '{bid}' mass is {m} kg; mass must be > 0")
        names = b.get("dofs", {})
        own = []
        single = "pitch_inertia" not in b and "roll_inertia" not in b
        own.append(("heave", names.get("heave", bid if single else f"{bid}_heave"), m))
        for kind, key in (("pitch", "pitch_inertia"), ("roll", "roll_inertia")):
            if key in b:
                J = guard(value, b[key], params, f"body '{bid}' {key}")
                if J is not None and not J > 0:
                    errs.append(f"body '{bid}' {key} is {J}; inertia must be > 0")
                own.append((kind, names.get(kind, f"{bid}_{kind}"), J))
            elif kind in names:
                errs.append(f"body '{bid}' names a {kind} DOF but has no {key}")
        idx = {}
        for kind, dn, mm in own:
            idx[kind] = len(dofs)
            dofs.append(dn)
            mass.append(mm if mm is not None else 1.0)
        bodies[bid] = idx
        points[bid] = (idx, 0.0, 0.0)
        for pn, xy in b.get("points", {}).items():
            x = guard(value, xy[0], params, f"point '{bid}.{pn}' x")
            y = guard(value, xy[1], params, f"point '{bid}.{pn}' y")
            if x and "pitch" not in idx:
                errs.append(f"point '{bid}.{pn}' has x = {x} but body '{bid}' has no pitch DOF (give it a pitch_inertia)")
            if y and "roll" not in idx:
                errs.append(f"point '{bid}.{pn}' has y = {y} but body '{bid}' has no roll DOF (give it a roll_inertia)")
            points[f"{bid}.{pn}"] = (idx, x or 0.0, y or 0.0)
    if len(set(dofs)) != len(dofs):
        errs.append(f"duplicate DOF names {dofs}")
    n = len(dofs)

    def gvec(ref, what):
        g = np.zeros(n)
        if ref == "ground":
            return g, None
        if ref not in points:
            raise ModelError(f"{what}: '{ref}' is not a body, point or 'ground'")
        idx, x, y = points[ref]
        g[idx["heave"]] = 1.0
        if "pitch" in idx:
            g[idx["pitch"]] = x
        if "roll" in idx:
            g[idx["roll"]] = y
        return g, ref.split(".")[0]

    roads = []
    for r in doc["roads"]:
        if r["id"] in roads:
            errs.append(f"duplicate road id '{r['id']}'")
        roads.append(r["id"])
        for key in ("x", "y"):
            if key in r:
                guard(value, r[key], params, f"road '{r['id']}' {key}")
    nr = len(roads)
    K, C, Kr, Cr = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, nr)), np.zeros((n, nr))
    acts, Bu, links, elem = [], [], [], {}
    for sec, coef, sign in (("springs", "k", ">="), ("dampers", "c", ">=")):
        for e in doc.get(sec, []):
            what = f"{sec[:-1]} '{e['id']}'"
            if e["id"] in elem:
                errs.append(f"duplicate element id '{e['id']}'")
            g1 = guard(gvec, e["from"], what)
            g2 = guard(gvec, e["to"], what)
            v = guard(value, e[coef], params, f"{what} {coef}")
            if v is not None and v < 0:
                errs.append(f"{what}: {coef} = {v}; {'stiffness' if coef == 'k' else 'damping'} must be >= 0")
            if g1 is None or g2 is None or v is None:
                continue
            if "curve" in e and ("rebound" in e or "compression" in e):
                errs.append(f"{what} has both a curve and rebound/compression")
            elif "curve" in e:
                ce = curve_error(e["curve"], f"{what} curve")
                if ce:
                    errs.append(ce)
            for a, b in (("rebound", "compression"), ("compression", "rebound"), ("c_min", "c_max"),
                         ("c_max", "c_min")):
                if a in e and b not in e:
                    errs.append(f"{what} gives {a} but not {b}")
            law = {}
            for key in ("rebound", "compression", "c_min", "c_max"):
                if key in e:
                    law[key] = guard(value, e[key], params, f"{what} {key}")
                    if law[key] is not None and law[key] < 0:
                        errs.append(f"{key} of {what} is {law[key]}; it must be >= 0")
            lo, hi = law.get("c_min"), law.get("c_max")
            if lo is not None and hi is not None and v is not None:
                if lo > hi:
                    errs.append(f"{what}: c_max = {hi} is below c_min = {lo}")
                elif v < lo:
                    errs.append(f"{what}: c_min = {lo} is above c = {v}")
                elif v > hi:
                    errs.append(f"{what}: c_max = {hi} is below c = {v}")
            g = g1[0] - g2[0]
            elem[e["id"]] = (sec, g, None, v)
            (K if coef == "k" else C)[:] += v * np.outer(g, g)
            if coef == "k" and v > 0:
                links.append((g1[1], g2[1]))
    for e in doc.get("tyres", []):
        what = f"tyre '{e['id']}'"
        if e["id"] in elem:
            errs.append(f"duplicate element id '{e['id']}'")
        gp = guard(gvec, e["point"], what)
        if e["road"] not in roads:
            errs.append(f"{what}: road '{e['road']}' is not a road input")
            continue
        kt = guard(value, e["k"], params, f"{what} k")
        ct = guard(value, e.get("c", 0), params, f"{what} c")
        if kt is not None and not kt > 0:
            errs.append(f"{what}: k = {kt}; tyre stiffness must be > 0")
        if ct is not None and ct < 0:
            errs.append(f"{what}: c = {ct}; damping must be >= 0")
        if gp is None or kt is None or ct is None:
            continue
        j = roads.index(e["road"])
        g = gp[0]
        elem[e["id"]] = ("tyres", g, j, kt)
        K += kt * np.outer(g, g)
        C += ct * np.outer(g, g)
        Kr[:, j] += kt * g
        Cr[:, j] += ct * g
        links.append((gp[1], None))
    for e in doc.get("actuators", []):
        what = f"actuator '{e['id']}'"
        g1 = guard(gvec, e["from"], what)
        g2 = guard(gvec, e["to"], what)
        if "max_force" in e:
            mf = guard(value, e["max_force"], params, f"{what} max_force")
            if mf is not None and not mf > 0:
                errs.append(f"{what}: max_force must be > 0")
        if g1 is None or g2 is None:
            continue
        acts.append(e["id"])
        Bu.append(g1[0] - g2[0])
        elem[e["id"]] = ("actuators", g1[0] - g2[0], None, None)
    for e in doc.get("stops", []):
        what = f"stop '{e['id']}'"
        if e["id"] in elem:
            errs.append(f"duplicate element id '{e['id']}'")
        g1 = guard(gvec, e["from"], what)
        g2 = guard(gvec, e["to"], what)
        for key, strict in (("compression_gap", True), ("rebound_gap", True), ("k", True), ("c", False)):
            if key in e:
                x = guard(value, e[key], params, f"{what} {key}")
                if x is not None and (x <= 0 if strict else x < 0):
                    errs.append(f"{key} of {what} is {x}; it must be {'> 0' if strict else '>= 0'}")
        if g1 is None or g2 is None:
            continue
        elem[e["id"]] = ("stops", g1[0] - g2[0], None, None)
    # connectivity through springs and tyres (None = road/ground); like positive definiteness,
    # checked only once every element is valid (so one mistake gives one error)
    reach, changed = {None} | (set(bodies) if errs else set()), True
    while changed:
        changed = False
        for p, q in links:
            if (p in reach) != (q in reach):
                reach |= {p, q}
                changed = True
    for bid in bodies:
        if bid not in reach:
            errs.append(f"body '{bid}' is not connected to the road or ground through springs and tyres")
    if not errs and np.min(np.linalg.eigvalsh(K)) <= 0:
        errs.append("stiffness matrix is not positive definite (free rigid-body motion)")
    # dof_order
    order = list(range(n))
    if "dof_order" in doc:
        do = doc["dof_order"]
        dups = sorted({d for d in do if do.count(d) > 1})
        if dups:
            errs.append(f"dof_order lists {dups} more than once (it must list each DOF exactly once)")
        elif sorted(do) != sorted(dofs):
            errs.append(f"dof_order {do} must list each of {dofs} exactly once")
        else:
            order = [dofs.index(d) for d in do]
    # outputs: linear in (q, q', q'', r)
    outputs = {}
    for name, ex in doc.get("outputs", {}).items():
        o = guard(output_row, ex, params, points, bodies, dofs, roads, elem, gvec, n, nr)
        if o is not None:
            outputs[name] = o
    if errs:
        raise ModelError("\n".join(errs))
    P = np.eye(n)[order]
    return {"dofs": [dofs[i] for i in order], "M": np.diag(np.array(mass)[order]), "K": P @ K @ P.T,
            "C": P @ C @ P.T, "Kr": P @ Kr, "Cr": P @ Cr, "Bu": P @ (np.array(Bu).T if Bu else np.zeros((n, 0))),
            "roads": roads, "actuators": acts, "params": params, "doc": doc,
            "outputs": {k: {"x": P @ v["x"], "v": P @ v["v"], "a": P @ v["a"], "r": v["r"], "kind": v["kind"]} for k, v in outputs.items()}}


def output_row(ex, params, points, bodies, dofs, roads, elem, gvec, n, nr):
    """Linear combination: dict with coefficient vectors on q ('x'), q' ('v'), q'' ('a'), r ('r')."""
    def zero():
        return {"x": np.zeros(n), "v": np.zeros(n), "a": np.zeros(n), "r": np.zeros(nr), "c": 0.0, "kinds": set()}

    def const(c):
        z = zero()
        z["c"] = c
        return z

    def is_const(z):
        return not z["kinds"]

    def ev(node):
        t = node[0]
        if t == "sig":
            _, fn, arg = node
            z = zero()
            if fn in ("x", "v", "a"):
                if arg in dofs and arg not in points:
                    g = np.zeros(n)
                    g[dofs.index(arg)] = 1.0
                else:
                    g, _ = gvec(arg, f"output {ex!r}")
                z[fn] += g
                z["kinds"].add(fn)
            elif fn == "r":
                if arg not in roads:
                    raise ModelError(f"output {ex!r}: '{arg}' is not a road input")
                z["r"][roads.index(arg)] = 1.0
                z["kinds"].add("x")
            else:
                if arg not in elem:
                    raise ModelError(f"output {ex!r}: '{arg}' is not an element")
                if fn == "contact" and elem[arg][0] != "tyres":
                    raise ModelError(f"output {ex!r}: contact() takes a tyre")
                sec, g, j, coef = elem[arg]
                z["x"] += g
                if j is not None:
                    z["r"][j] -= 1.0
                z["kinds"].add(fn)
            return z
        if t == "num" or t == "name" or t == "call":
            return const(eval_num(node, params))
        if t == "neg":
            z = ev(node[1])
            return {k: (-v if k != "kinds" else v) for k, v in z.items()}
        a, b = ev(node[1]), ev(node[2])
        if t in "+-":
            s = 1 if t == "+" else -1
            return {k: (a[k] + s * b[k] if k != "kinds" else a[k] | b[k]) for k in a}
        if t == "*":
            if is_const(a) or is_const(b):
                c, z = (a["c"], b) if is_const(a) else (b["c"], a)
                return {k: (c * v if k != "kinds" else v) for k, v in z.items()}
        if t == "/" and is_const(b):
            return {k: (v / b["c"] if k != "kinds" else v) for k, v in a.items()}
        if is_const(a) and is_const(b):
            return const(eval_num(node, params))
        raise ModelError(f"output {ex!r} is not linear in the signals")

    z = ev(parse(ex))
    if len(z["kinds"]) != 1:
        raise ModelError(f"output {ex!r} mixes signal kinds {sorted(z['kinds'])}")
    return {"x": z["x"], "v": z["v"], "a": z["a"], "r": z["r"], "kind": z["kinds"].pop()}


# ---------------------------------------------------------------- checks

def close(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.allclose(a, b, rtol=1e-12, atol=1e-12 * max([1.0] + list(np.abs(b).ravel())))


def main():
    import full_car
    import half_car
    import mpv_pitch_plane as mpv
    import quarter_car as qc

    hc = half_car.build(1500.0)
    ref = {
        "quarter-car": dict(M=qc.M, C=qc.C, K=qc.K, Kr=qc.Kr, Bu=qc.Bu, dofs=qc.DOFS, roads=["road"]),
        "half-car": dict(M=hc[0], C=hc[1], K=hc[2], Kr=hc[3], Bu=np.zeros((4, 0)), dofs=half_car.DOFS, roads=["front", "rear"]),
        "mpv-pitch-plane": dict(M=mpv.M, C=mpv.C, K=mpv.K, Kr=mpv.Kr, Bu=np.zeros((4, 0)), dofs=mpv.DOFS, roads=["front", "rear"]),
        "full-car": dict(M=full_car.M, C=full_car.C, K=full_car.K, Kr=full_car.Kr, Bu=full_car.Bu, dofs=full_car.DOFS, roads=["fr", "fl", "rr", "rl"]),
    }
    contract_outputs = {
        "quarter-car": ["body", "wheel", "travel", "tire_deflection", "body_velocity", "wheel_velocity", "body_accel"],
        "half-car": ["front_body", "rear_body", "front_wheel", "rear_wheel", "heave", "pitch"],
        "mpv-pitch-plane": [],
        "full-car": ["heave", "pitch", "roll"] + [f"{c}_{s}" for c in ["fr", "fl", "rr", "rl"] for s in ["body", "wheel", "travel"]],
    }
    ok = True
    lines = []
    for path in sorted((ROOT / "models").glob("*.toml")):
        try:
            m = load(path)
        except ModelError as e:
            lines.append(f"FAIL {path.name}: {e}")
            ok = False
            continue
        doc = m["doc"]
        r = ref.get(doc["id"])
        status = []
        for pname, p in doc.get("parameters", {}).items():
            for key in ("unit", "label", "min", "max", "step"):
                if key not in p:
                    status.append(f"parameter {pname} lacks {key}")
        for key in ("source", "description"):
            if key not in doc:
                status.append(f"no {key}")
        if r is None:
            status.append("no hand-derived reference")
        else:
            for key in ("M", "C", "K", "Kr", "Bu"):
                if not close(m[key], r[key]):
                    status.append(f"{key} differs from the hand derivation")
            if not np.allclose(m["Cr"], 0):
                status.append("C_r not zero")
            if m["dofs"] != r["dofs"]:
                status.append(f"DOF order {m['dofs']} != {r['dofs']}")
            if m["roads"] != r["roads"]:
                status.append(f"roads {m['roads']} != {r['roads']}")
        missing = [o for o in contract_outputs.get(doc["id"], []) if o not in m["outputs"]]
        if missing:
            status.append(f"missing contract outputs {missing}")
        if status:
            ok = False
        lines.append(f"{'ok  ' if not status else 'FAIL'} {path.name}: id {doc['id']}, DOFs {m['dofs']}, roads {m['roads']}, "
                     f"actuators {m['actuators']}, {len(m['params'])} parameters (all within [min, max]), "
                     f"{len(m['outputs'])} outputs; M, C, K, K_r, B_u equal the hand derivation" + (": " + "; ".join(status) if status else ""))
        # a few output rows, spelled out
        for oname in ("front_body", "fr_body", "rl_body", "body_accel", "tire_deflection", "front_tire_deflection"):
            if oname in m["outputs"]:
                o = m["outputs"][oname]
                nz = {k: [float(x) for x in o[k]] for k in ("x", "v", "a", "r") if np.any(o[k])}
                lines.append(f"       output {oname} = {doc['outputs'][oname]!r} -> coefficients {nz}")

    lines.append("")
    # the fixtures
    tokens = {  # what the `# at:` position must start with
        "unknown_top_level_key": "bodys", "unknown_body_key": "mas", "syntax_error": "kg",
        "missing_reference": '"axle"', "duplicate_body_id": '"wheel"', "negative_mass": "-60", "zero_mass": "0",
        "negative_stiffness": "-16812", "negative_damping": "-1000", "not_connected": '"passenger"',
        "non_finite_inf": "inf", "non_finite_nan": "nan", "unknown_parameter": '"m_s"',
        "malformed_expression": '"2 * * k"', "unsupported_format_version": "2", "point_without_pitch": "0.5",
        "output_unknown_body": '"x(chassis)"', "parameter_out_of_range": "700", "duplicate_dof": '"body"]',
        # the nonlinear laws
        "gravity_not_positive": "-9.81", "curve_one_point": "[[0, 0]]", "curve_unsorted": "[0, 0]]",
        "curve_not_increasing": "[0.02, -5]", "curve_not_through_origin": "[[-0.01, -100]",
        "curve_origin_force": "[0, 5]", "curve_not_finite": "inf", "curve_point_shape": "[0.02]",
        "damper_curve_and_rebound": "[[-1, -500]", "damper_rebound_only": "1500",
        "damper_negative_rebound": "-1500", "damper_c_below_c_min": "1200", "damper_c_max_below_c_min": "200",
        "damper_c_max_only": "4000", "stop_zero_gap": "0", "stop_negative_rebound_gap": "-0.05",
        "stop_duplicate_id": '"damper"', "stop_unknown_body": '"axle"',
        "output_contact_not_tyre": '"contact(suspension)"',
    }
    fixtures = sorted((ROOT / "tests" / "invalid_models").glob("*.toml"))
    for path in fixtures:
        text = path.read_text().splitlines()
        mexp = re.fullmatch(r"# expect: (.+)", text[0])
        mat_ = re.fullmatch(r"# at: (\d+):(\d+)", text[1])
        status = []
        if not mexp or not mat_:
            status.append("header lines missing")
        else:
            expect, line, col = mexp.group(1), int(mat_.group(1)), int(mat_.group(2))
            tok = tokens.get(path.stem)
            at = text[line - 1][col - 1:]
            if tok is None or not at.startswith(tok):
                status.append(f"position {line}:{col} shows {at!r}, expected {tok!r}")
            try:
                load(path)
                status.append("validated without error")
                msgs = []
            except ModelError as e:
                msgs = str(e).split("\n")
                if len(msgs) != 1:
                    status.append(f"{len(msgs)} errors: {msgs}")
                elif expect not in msgs[0]:
                    status.append(f"message {msgs[0]!r} lacks {expect!r}")
        if status:
            ok = False
        lines.append(f"{'ok  ' if not status else 'FAIL'} invalid_models/{path.name} ({text[1][2:]}): "
                     + ("; ".join(status) if status else f"one error: {msgs[0]}"))
    extra = set(tokens) - {p.stem for p in fixtures}
    if extra:
        ok = False
        lines.append(f"FAIL missing fixtures {sorted(extra)}")
    print("#### Model files and fixtures (independent Python validator)\n\n```text\n" + "\n".join(lines) + "\n```\n")
    return ok


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
