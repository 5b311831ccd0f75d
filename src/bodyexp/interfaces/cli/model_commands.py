"""Commands about the model itself: one run, the settings, the speed benchmark."""

from __future__ import annotations

import argparse

from ...model.config import LEARNING_CASES, describe
from ...model.files import json_text
from ...model.registered import BASELINES, extra_of
from ...model.schemes import scheme
from .common import (
    CLIError,
    output_dir,
    positive,
    progress_bar,
    require,
    settings_args,
    settings_from_args,
)


def cmd_run(args: argparse.Namespace) -> int:
    from ...model.runs.run import run

    settings = settings_from_args(args)
    extra = extra_of(settings.case.name, settings.learning.learner)
    if extra is not None:
        require(extra)
    out = output_dir("--out", args.out) if args.out else None
    bar = progress_bar(settings.run.trials, "trials", not args.no_progress)

    def progress(done: int, total: int, streak: int) -> None:
        bar.update(done - bar.n)
        bar.set_postfix(streak=streak, refresh=False)

    if args.diagnose is not None:
        positive("--diagnose", args.diagnose, 1, 100_000)
        if settings.learning.learner != "q-table" or settings.case.name in BASELINES:
            raise CLIError("--diagnose plays a learned table: it needs learning.learner = "
                           "'q-table' and a learning case")  # fmt: skip
    try:
        result = run(settings, args.seed, progress=progress)
    finally:
        bar.close()
    summary = result.summary()
    if args.diagnose is not None:
        from ...model.runs.diagnose import diagnose

        summary["diagnosis"] = diagnose(result, args.diagnose, args.seed).to_dict()
    if out is not None:
        result.save(out)
        summary["out"] = str(out)
    if args.json:
        print(json_text(json_summary(summary)))
    else:
        print(readable(summary, settings))
    return 0


def json_summary(s: dict) -> dict:
    """A run's summary as ``run --json`` prints it: the request counts named by what they
    count (the decisions taken while a request stood, obeyed or refused, after the
    requests sent; a symbol scheme's speech acts as the symbols said), the rest as
    stored."""
    symbols = s.get("case") in LEARNING_CASES and scheme(s["case"]).message == "symbol"
    out = {}
    for key, value in s.items():
        if key in ("requests_accepted", "requests_refused"):
            continue
        if key == "requests_sent" and symbols:
            out["symbols_said"] = value
            continue
        out[key] = value
        if key == "requests_sent":
            out["decisions_obeying_a_request"] = s["requests_accepted"]
            out["decisions_refusing_a_request"] = s["requests_refused"]
    return out


def readable(s: dict, settings=None) -> str:
    """A run's summary as a few lines of text (``settings``: the run's, for the meaning
    of its request counts and for the settings that differ from the defaults)."""
    from ...model.config import non_defaults

    lines = [
        f"bodyexp run: {s['world']} width {s['width']:g} mm, case {s['case']}, seed {s['seed']}",
    ]
    if settings is not None:
        changed = non_defaults(settings, ("world.name", "world.width", "case.name", "run.trials"))
        if changed:
            lines.append("  settings not at their defaults: "
                         + ", ".join(f"{k}={v}" for k, v in changed.items()))  # fmt: skip
    if s["case"] in BASELINES:  # one trial, no learning
        ended = next(k for k, v in s["outcomes"].items() if v)
        lines.append(f"  {s['case']} (one trial, no learning): every robot at its goal in "
                     f"{s['env_steps']} steps" if s["converged"] else
                     f"  {s['case']} (one trial, no learning): ended by {ended.replace('_', ' ')} "
                     f"after {s['env_steps']} steps")  # fmt: skip
    elif s["converged"]:
        lines.append(
            f"  converged at trial {s['trials_to_convergence']}, "
            f"{s['steps_at_convergence']:.1f} steps per trial over the final streak"
        )
    else:
        lines.append(f"  did not converge in {s['trials_run']} trials")
    oc = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items())
    lines.append(f"  trials run {s['trials_run']} ({oc})")
    lines.append(f"  env steps {s['env_steps']}, decisions {s['decisions']}")
    if s["case"] in LEARNING_CASES and scheme(s["case"]).message == "symbol":
        lines.append(f"  symbols said {s['requests_sent']} (speech decisions; seen by the robot "
                     "perceiving the speaker, never answered)")  # fmt: skip
    elif s["case"] in LEARNING_CASES and scheme(s["case"]).speech:
        seen = s["requests_accepted"] + s["requests_refused"]
        lines.append(
            f"  requests sent {s['requests_sent']} (speech decisions); decisions taken while "
            f"a request stood {seen}: obeyed {s['requests_accepted']}, refused "
            f"{s['requests_refused']} ("
            + (
                "each request is answered once"
                if settings is not None and settings.case.request_answer == "once"
                else "a standing request can be answered at several decisions"
            )
            + ")"
        )
    ev = s.get("evaluation")
    if ev is not None:
        length = f", {ev['steps']:.1f} steps on average" if ev["steps"] is not None else ""
        lines.append(f"  learned policy played without learning: every robot at its goal in "
                     f"{ev['goals']} of {ev['trials']} trials{length}")  # fmt: skip
    rate = s["env_steps"] / s["seconds"] / 1e6 if s["seconds"] > 0 else float("nan")
    lines.append(f"  {s['seconds']:.2f} s ({rate:.2f} M steps/s), settings {s['settings_hash']}")
    d = s.get("diagnosis")
    if d is not None:

        def f(v, spec=".2f"):
            return "–" if v is None else format(v, spec)

        lines.append(f"  its communication, over {d['trials']} trials of each play: success "
                     f"{f(d['success'])} as learned, {f(d['success_dropped'])} with every message "
                     f"dropped, {f(d['success_random'])} with random contents; speech "
                     f"{f(d['speech_share'])} of the decisions, entropy {f(d['speech_entropy'])} "
                     f"of {f(d['speech_entropy_max'])} bits; information between the message "
                     f"heard and the action {f(d['information'], '.3f')} bits; requests obeyed "
                     f"{f(d['obeyed'])}")  # fmt: skip
    if "out" in s:
        lines.append(f"  written to {s['out']}")
    return "\n".join(lines)


def cmd_settings(args: argparse.Namespace) -> int:
    from ...model import readers

    settings = settings_from_args(args)
    reading = readers.reading(settings)
    read = set(readers.read_keys(settings, reading))
    if args.json:
        print(json_text({"settings": settings.to_dict(), "settings_hash": settings.hash,
                         "read": sorted(read), "unread_changed": settings.unread()},
                        indent=2, sort_keys=True))  # fmt: skip
        return 0
    flat = {f"{sec}.{k}": v for sec, d in settings.to_dict().items() for k, v in d.items()}
    for key, typ, default, doc in describe():
        value = flat[key]
        mark = "" if value == default else f"   (default {default!r})"
        here = "" if key in read else f"; not by a run of these settings ({reading.describe()})"
        print(f"{key} = {value!r}  [{typ}]{mark}\n    {doc}\n"
              f"    read by {readers.readers_of(settings, key)}{here}")  # fmt: skip
    print(f"run key (of the settings a run of these reads): {settings.hash}")
    for key in settings.unread():
        print(f"note: {readers.why_unread(settings, key, reading)}: a run refuses it")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from ...model.runs.bench import benchmark

    positive("--python-trials", args.python_trials, 1, 100_000)
    settings = settings_from_args(args)
    figures = benchmark(settings, trials=settings.run.trials, python_trials=args.python_trials,
                        seed=args.seed)  # fmt: skip
    if args.json:
        print(json_text(figures))
    else:
        for k, v in figures.items():
            print(f"{k}: {v}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "run",
        help="one learning run: trials until convergence or the budget",
        description=(
            "One learning run. Prints a summary: whether and when the robots converged "
            "(100 goal trials in a row), outcomes, requests. --out writes settings.json, "
            "summary.json, trials.csv (one row per trial) and qtables.npz."
        ),
    )
    settings_args(p)
    p.add_argument("--seed", type=int, default=0,
                   help="random seed, an integer in [0, 2**63) (default 0)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--out", metavar="DIR", help="write settings, records and Q-tables here")
    p.add_argument("--diagnose", type=int, metavar="TRIALS", default=None,
                   help="then play the learned tables TRIALS trials as learned, with every "
                        "message dropped and with random contents, and say how the robots "
                        "speak (entropy) and how much a hearer's action depends on what it "
                        "heard (mutual information, obeyed share); q-table only")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "settings",
        help="list every setting with its value, unit and source",
        description="Every setting with its value and documentation (P = paper, D = ours).",
    )
    settings_args(p)
    p.add_argument("--json", action="store_true", help="print the settings as JSON")
    p.set_defaults(func=cmd_settings)

    p = sub.add_parser(
        "bench",
        help="measure steps and decisions per second, compiled and plain Python",
        description=(
            "Measures environment steps per second (one step = both robots advanced by dt) "
            "and decisions per second of the compiled loop in one learning run of --trials "
            "trials (default 30000) that ignores convergence, then the same code as plain "
            "Python (a second copy imported with numba's JIT disabled, in this process) on "
            "a shorter run, their ratio, and whether both paths give identical records on "
            "the shorter run."
        ),
    )
    settings_args(p)
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--python-trials", type=int, default=200, metavar="N",
                   help="trials of the plain-Python run, 1..100000 (default 200)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.set_defaults(func=cmd_bench)
