"""fpmpc: moving-obstacle avoidance for rectangular omnidirectional robots by FPM + MPC."""

from fpmpc.errors import FpmpcError, ObservationError, ParameterError, ScenarioError
from fpmpc.method.controller import FPMPC, Command, Controller, Diagnostics, Observation
from fpmpc.method.params import ControllerParams
from fpmpc.method.qp import SolveResult, SolveStatus
from fpmpc.methods import METHODS, make_controller
from fpmpc.model.obstacles import CurrentModel, Obstacles, SweptModel
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios.scenario import Scenario, builtin_scenarios, load_scenario, scenario_from_dict
from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import Outcome, SimulationSettings, Trajectory, simulate

__all__ = [
    "FPMPC",
    "METHODS",
    "Command",
    "Controller",
    "ControllerParams",
    "CurrentModel",
    "Diagnostics",
    "FpmpcError",
    "Observation",
    "ObservationError",
    "Obstacles",
    "Outcome",
    "ParameterError",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "SimulationSettings",
    "SolveResult",
    "SolveStatus",
    "SweptModel",
    "Trajectory",
    "builtin_scenarios",
    "load_scenario",
    "make_controller",
    "metrics",
    "scenario_from_dict",
    "simulate",
]
__version__ = "0.1.0"
