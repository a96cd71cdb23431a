#!/usr/bin/env python3
"""Moves jointrig's sources into issue 10's folders, mechanically, and rewrites every reference.

A one-time tool, prepared while the session's helpers worked on the flat tree and not yet run on
main (a cold rebuild of the moved tree did not fit that session; see issue 10's note). Use, at
the root of a clean checkout of main, on a quiet machine:

    python3 scripts/restructure-layout.py --dry-run     # the moves it would make
    python3 scripts/restructure-layout.py               # git mv + rewritten includes and paths
    git apply -3 scripts/restructure-layout.patch       # the hand-made part: CMake libraries per
                                                        # folder (daemon_core, cli, service;
                                                        # web_base apart from the server), the
                                                        # README layout table, web/auth.hpp
    cmake --preset release && cmake --build --preset release -j2 && ctest --preset release

then delete both files in the same commit. Files already in their new place are left alone, so
it can run again after a merge. A source file that no rule places stops the script, listed,
before anything moves: add it to a table below.
"""
import os
import re
import subprocess
import sys

DRY = "--dry-run" in sys.argv

RT_CORE = {
    "core": "types limits check field_error rig plant_params fft",
    "linear": "state_space lti diagram closed_loop plant_model",
    "blocks": "dob mnc ltob vdo lvob fpido errc rrc force_impulse integrator low_pass ttc_ip "
              "ttc_pid velocity_pi",
    "design": "design_errc design_rrc design_ttc",
    "controllers": "controller",
    "loop": "rt_loop rt_thread spsc telemetry timing_stats supervisor oscillation_detector "
            "recording signals",
    "experiment": "metrics frf",
}
RIGS = {
    "profile": "profile toml_reader",
    "sim": "sim_rig sim_bench sim_config rng sim_delay",
}
DAEMON = {
    "plan": "plan json_schema design_document analysis_document expectations plan_check "
            "stability_check",
    "engine": "daemon_runner experiment_run experiment_runner recorder",
    "results": "run_records hdf5_export",
    "scheduler": "scheduler",
    "service": "lab_service jointrigd_main control_socket analysis_pool",
    "config": "config",
    "access": "token_store",
    "cli": "cli cli_spec cli_token cli_analyze cli_design cli_run jointrig_main http_client "
           "cli_client cli_estop cli_submit cli_fetch cli_rig cli_emulate cli_accept",
}
# Where a stem no table names goes, by prefix (new files of the session's helpers).
PREFIX_RULES = [
    ("rigs/", "can_", "rigs/can/"),
    ("rigs/", "cia402", "rigs/can/"),
    ("rigs/", "odrive", "rigs/can/"),
    ("rigs/", "torque_sensor", "rigs/can/"),
    ("rigs/", "emulat", "rigs/can/"),
    ("rigs/", "bus_budget", "rigs/can/"),
    ("rigs/", "socketcan", "rigs/can/"),
    ("rigs/", "seqpacket", "rigs/can/"),
    ("daemon/", "cli_", "daemon/cli/"),
    ("daemon/", "plan_", "daemon/plan/"),
]
# Files that stay where they are (the folder's top: wiring, data, docs).
STAY_TOP = {"rigs/rig_factory", "rigs/embed_profiles", "web/", "db/"}


def table(top, groups):
    out = {}
    for sub, stems in groups.items():
        for stem in stems.split():
            out[f"{top}/{stem}"] = f"{top}/{sub}/{stem}"
    return out


STEMS = {}
STEMS.update(table("rt_core", RT_CORE))
STEMS.update(table("rigs", RIGS))
STEMS.update(table("daemon", DAEMON))

# Tests whose stem is not a source's: where they go (relative to tests/<top>/).
TEST_STEMS = {
    "rt_core": {
        "controller_alloc": "controllers", "controller_ltc_dob": "controllers",
        "controller_rrc_ltc": "controllers", "controller_saturation": "controllers",
        "controller_ttc_mnc": "controllers", "controller_ttc_pid": "controllers",
        "errc_ltc": "controllers", "force_impulse_ltc": "controllers",
        "velocity_pi_controller": "controllers", "low_pass_integrator": "blocks",
        "drivability": "analysis", "frequency_response": "analysis", "loop_cut": "analysis",
        "stability": "analysis", "closed_forms": "analysis", "tables": "analysis",
        "conventions": "core", "alloc_counter": "loop",
    },
    "daemon": {
        "engine": "engine", "jointrigd": "service", "analysis_api": "service",
        "openapi_conformance": "service", "cli_analyze": "cli", "cli_design": "cli",
        "cli_design_errc": "cli", "cli_run": "cli", "cli_token": "cli", "run_cli": "cli",
        "json_schema": "plan",
    },
    "rigs": {},
}


def git(*args):
    return subprocess.run(["git", *args], check=True, capture_output=True, text=True).stdout


def source_files():
    return [f for f in git("ls-files").split("\n") if f]


def placed(path):
    """The new path of a source file, or None if it stays."""
    top = path.split("/")[0]
    if top not in ("rt_core", "rigs", "daemon"):
        return None
    if path.count("/") != 1:
        return None  # already in a sub-folder (or a data folder such as rigs/plans)
    base = os.path.basename(path)
    stem, ext = os.path.splitext(base)
    if ext not in (".cpp", ".hpp", ".h", ".json"):
        return None
    if ext == ".json" and stem != "plan_schema":
        return None
    key = f"{top}/{stem}"
    if key in STEMS:
        return STEMS[key] + ext
    for t, prefix, dest in PREFIX_RULES:
        if path.startswith(t) and stem.startswith(prefix):
            return dest + base
    if key in STAY_TOP:
        return None
    raise KeyError(path)


def placed_test(path, moves):
    parts = path.split("/")
    if len(parts) != 3 or parts[0] != "tests" or parts[1] not in TEST_STEMS:
        return None
    top, base = parts[1], parts[2]
    stem, ext = os.path.splitext(base)
    if ext not in (".cpp", ".hpp"):
        return None
    stem = stem[:-5] if stem.endswith("_test") else stem
    if stem in TEST_STEMS[top]:
        return f"tests/{top}/{TEST_STEMS[top][stem]}/{base}"
    for old, new in moves.items():
        if old.startswith(top + "/") and os.path.splitext(os.path.basename(old))[0] == stem:
            sub = new.split("/")[1]
            return f"tests/{top}/{sub}/{base}"
    return None  # spans the folder: stays at tests/<top>/


def main():
    files = source_files()
    moves, unplaced = {}, []
    for f in files:
        try:
            new = placed(f)
        except KeyError:
            unplaced.append(f)
            continue
        if new and new != f:
            moves[f] = new
    if unplaced:
        print("no rule places these files:\n  " + "\n  ".join(unplaced), file=sys.stderr)
        sys.exit(1)
    test_moves = {}
    for f in files:
        new = placed_test(f, moves)
        if new and new != f:
            test_moves[f] = new
    for old, new in sorted({**moves, **test_moves}.items()):
        print(f"{old} -> {new}")
    if DRY:
        return
    for old, new in {**moves, **test_moves}.items():
        os.makedirs(os.path.dirname(new), exist_ok=True)
        git("mv", old, new)

    # Rewrite references: includes in C++, paths in CMake, scripts and docs.
    path_map = {**moves, **test_moves}
    header_map = {o: n for o, n in path_map.items() if o.endswith((".hpp", ".h"))}
    inc_re = re.compile(r'(#include\s+")([^"]+)(")')
    generated = {"daemon/plan_schema_embedded.hpp"}
    for f in source_files():
        if not os.path.isfile(f) or "node_modules" in f:
            continue
        try:
            text = open(f, encoding="utf-8").read()
        except UnicodeDecodeError:
            continue
        new = text
        if f.endswith((".cpp", ".hpp", ".h")):
            new = inc_re.sub(
                lambda m: m.group(1) + header_map.get(m.group(2), m.group(2)) + m.group(3), new)
        elif f.endswith((".md", ".txt", ".cmake", ".sh", ".py", ".mjs", ".json", ".toml")) or \
                f.startswith(("scripts/", ".ci/")) or os.path.basename(f) == "CMakeLists.txt":
            # Whole path tokens only: "rt_core/dob.hpp" but not "rt_core/controllers/dob.cpp".
            for old, nw in sorted(path_map.items(), key=lambda kv: -len(kv[0])):
                new = re.sub(r"(?<![\w/.])" + re.escape(old) + r"(?![\w.])", nw, new)
            for old, nw in sorted(path_map.items(), key=lambda kv: -len(kv[0])):
                stem_old, stem_new = os.path.splitext(old)[0], os.path.splitext(nw)[0]
                # markdown links "rt_core/dob" (no extension) and test lists "rt_core/rt_loop"
                new = re.sub(r"(?<![\w/.])" + re.escape(stem_old) + r"(?=[\s)`'\"\]])",
                             stem_new, new) if f.endswith((".md", "CMakeLists.txt")) else new
        if new != text:
            open(f, "w", encoding="utf-8").write(new)
    del generated


if __name__ == "__main__":
    main()
