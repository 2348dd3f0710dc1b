"""Running a scenario: assembly, the step vocabulary, the Python and compiled loops, the recorder.

    from multilift_mj.run import Simulation, run_scenario
"""

from multilift_mj.run.recorder import Recorder, RunResult
from multilift_mj.run.simulation import LOOPS, Simulation, StepProbe, run_scenario
from multilift_mj.run.step import ExitStatus, NormalBlocks, Observation

__all__ = ["LOOPS", "ExitStatus", "NormalBlocks", "Observation", "Recorder", "RunResult", "Simulation", "StepProbe", "run_scenario"]
