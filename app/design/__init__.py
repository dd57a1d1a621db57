"""The design sub-commands of ``takoage``: each module gives ``add_arguments(parser)`` and
``run(args) -> int`` for ``app.cli`` to wire in.

- ``trim_cli``: ``takoage trim DESIGN.toml [--wind M/S] [--json]``, the static trim and the modes
  of the steady flight (physics.design.trim).
- ``evaluate_cli``: ``takoage evaluate DESIGN.toml ...``, seeded flights and their metrics
  (physics.design.evaluate).

Definitions of every figure they print: docs/design.md.
"""
