"""``arm-drake scenarios``: the named scenarios, one line each."""

from __future__ import annotations

from .base import Command


def arguments(p) -> None:
    p.add_argument("--config", metavar="FILE", help="a file of named scenarios")


def run(args) -> int:
    from ..config.load import scenario_descriptions

    described = scenario_descriptions(args.config)
    width = max(len(n) for n in described)
    print("\n".join(f"{name:{width}s}  {text}".rstrip() for name, text in described.items()))
    return 0


COMMAND = Command(name="scenarios", help="list the named scenarios (packaged, or of --config), one line each",
                  arguments=arguments, run=run)
