import sys

from .cli.main import command_line

sys.exit(command_line())
