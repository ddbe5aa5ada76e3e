"""``--help`` formatting for the ``frac`` commands: each option's default said once.

argparse's ``ArgumentDefaultsHelpFormatter`` appends ``(default: X)`` to every option, also when the
help text already states the default in words (``default: the calibration's``) and when the default is
``None`` ("computed"), which printed ``(default: calibration, 20) (default: None)``. This formatter
appends it only when the text does not mention a default and the default is a real value.
"""

from __future__ import annotations

import argparse


class DefaultsOnceHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``(default: X)`` only where the help text has none and X is not None/False/suppressed."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if "default" in text.lower() or "%(default)" in text:
            return text
        if action.default in (None, False, argparse.SUPPRESS) or not action.option_strings:
            return text
        if isinstance(action.default, list | tuple) and not action.default:
            return text
        return super()._get_help_string(action)


def use_defaults_once(parser: argparse.ArgumentParser) -> None:
    """Give every (sub-)parser that used ArgumentDefaultsHelpFormatter the :class:`DefaultsOnceHelpFormatter`."""
    if parser.formatter_class is argparse.ArgumentDefaultsHelpFormatter:
        parser.formatter_class = DefaultsOnceHelpFormatter
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                use_defaults_once(child)
