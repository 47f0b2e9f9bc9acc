"""One module per ``colorshift`` subcommand; :data:`COMMANDS` lists them in help order."""

from colorshift.cli.bench import bench
from colorshift.cli.calibrate import calibrate
from colorshift.cli.dataset import dataset
from colorshift.cli.demo import demo
from colorshift.cli.doctor import doctor
from colorshift.cli.estimate import estimate
from colorshift.cli.evaluate import evaluate
from colorshift.cli.gallery import gallery
from colorshift.cli.materials import materials
from colorshift.cli.filter_search import filter_search
from colorshift.cli.optics import optics
from colorshift.cli.render import render
from colorshift.cli.validate import validate

COMMANDS = [optics, materials, render, estimate, calibrate, validate, evaluate, filter_search, demo, gallery, dataset,
            bench, doctor]
