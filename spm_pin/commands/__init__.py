"""Subcommands of ``spm-pin``: one module each, discovered by :mod:`spm_pin.cli`."""
