"""One module per ``colorshift`` subcommand; :data:`COMMANDS` lists them in help order."""

from .bench import bench
from .dataset import dataset
from .demo import demo
from .doctor import doctor
from .estimate import estimate
from .optics import optics
from .render import render
from .validate import validate

COMMANDS = [optics, render, estimate, validate, demo, dataset, bench, doctor]
