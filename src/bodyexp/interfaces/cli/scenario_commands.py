"""Command-line commands about scenarios: list the shipped ones, show one."""

from __future__ import annotations

import argparse

from ...model.world import scenario
from .common import echo, output_file, require, settings_args, settings_from_args


def cmd_list(args: argparse.Namespace) -> int:
    import textwrap

    names = scenario.shipped()
    pad = max(len(n) for n in names) + 2
    for name in names:
        head = []
        for line in scenario.resolve(name).read_text(encoding="utf-8").splitlines():
            if not line.startswith("#"):
                break
            head.append(line.lstrip("# ").strip())
        head.append(f"Robots: {scenario.robot_count(name)}.")
        text = textwrap.fill(" ".join(head), width=96, initial_indent=f"{name:<{pad}}",
                             subsequent_indent=" " * pad)  # fmt: skip
        print(text)
    print(f"\n(files in {scenario.SHIPPED}; give any other scenario file by its path)")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    require("figures")
    out = output_file("--out", args.out, (".png", ".svg"))
    args.scenario = args.scenario or args.name
    settings = settings_from_args(args)
    from ...views.draw import draw_scenario

    world = settings.build_world()
    path = draw_scenario(settings, out)
    echo(f"wrote {path}: scenario {world.name}, {world.robots} robots "
          f"({scenario.robot_count(settings.world.name)}), {len(world.segments)} wall "
          "segments")  # fmt: skip
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "scenario",
        help="list the shipped scenarios, or draw one (a map and its robots)",
        description=(
            "A scenario is a TOML file: the bounds, the walls (segments, rectangles, "
            "polygons) and the robots (start, goal, heading); numbers may be expressions "
            "of its parameters (width, length, offset, robots, and its own). Every key, "
            "the expressions and three worked examples: docs/scenarios.md, also printed "
            "by `bodyexp scenario format`; the shipped scenarios: `bodyexp scenario list`."
        ),
    )
    verbs = p.add_subparsers(dest="verb", metavar="VERB", required=True,
                             parser_class=type(p))  # fmt: skip
    q = verbs.add_parser("list", help="the shipped scenarios")
    q.set_defaults(func=cmd_list)
    q = verbs.add_parser("format", help="print the scenario file format (docs/scenarios.md)")
    q.set_defaults(func=lambda args: print(scenario.format_text()) or 0)
    q = verbs.add_parser("show", help="draw a scenario with its robots at their starts",
                         description="Draws the scenario (walls, starts, headings, goals) "
                         "with the given settings' parameters and checks it.")  # fmt: skip
    q.add_argument("name", metavar="NAME|FILE.toml", help="a shipped scenario or a file")
    q.add_argument("--out", required=True, metavar="FILE.png",
                   help="FILE.png or FILE.svg (missing folders are made)")  # fmt: skip
    settings_args(q)
    q.set_defaults(func=cmd_show)
