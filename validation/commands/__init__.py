"""One module per ``colorshift`` subcommand; :data:`COMMANDS` lists them in help order."""

from .dataset import dataset
from .doctor import doctor
from .estimate import estimate
from .optics import optics
from .render import render

COMMANDS = [optics, render, estimate, doctor, dataset]
