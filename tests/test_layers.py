"""Imports go one way: the evaluation and the reporting read a run's log and tables, and never import
the simulator or the controllers (a log from another simulator is evaluated the same way)."""

import subprocess
import sys

import pytest


def _upper_layers_imported_by(package: str) -> str:
    """The simulator, controller and app modules (printed as a list) that importing every module of
    `package` brings in."""
    code = ("import importlib, pkgutil, sys, adonis_drake." + package + " as p\n"
            "for m in pkgutil.iter_modules(p.__path__): importlib.import_module(p.__name__ + '.' + m.name)\n"
            "print(sorted(n for n in sys.modules if n.startswith(('adonis_drake.sim', 'adonis_drake.controllers',"
            " 'adonis_drake.app'))))")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()


@pytest.mark.parametrize("package", ["evaluation", "reporting"])
def test_evaluation_and_reporting_do_not_import_the_simulator(package):
    out = _upper_layers_imported_by(package)
    assert out == "[]", out


def test_planning_does_not_import_the_controllers():
    """The planner knows the body only; a controller's plan (the force field's points) is made from
    it before the run, and no planning module reads a controller."""
    out = _upper_layers_imported_by("planning")
    assert out == "[]", out


def test_building_and_running_a_diagram_does_not_import_pandas():
    """pandas (~0.25 s to import) is for tables: the start-up of a run (import, model, diagram) and
    its simulation need none; the contact meter's column names come from the evaluation without it."""
    code = ("import sys, dataclasses\n"
            "from adonis_drake.sim.scenario import default_scenario_path, load_scenario\n"
            "from adonis_drake.sim.diagrams import make_macarena_diagram\n"
            "s = load_scenario(default_scenario_path('joint-torque'))\n"
            "make_macarena_diagram(dataclasses.replace(s, plant=dataclasses.replace(s.plant, self_contact=True)))\n"
            "print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False", out
