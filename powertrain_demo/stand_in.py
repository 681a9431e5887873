"""Stand-in FMUs with a layout's ports and no physics, built with pythonfmu.

Each stand-in copies its inputs to its outputs (output k <- input k, cyclically), and
can be told to refuse steps from a given time (``fail_at_s`` parameter, with a log line):
enough to measure the master's FMI
overhead floor (``benchmarks/bench_demo.py``) and to test the master's status checks,
clean-up and partial recordings without the real models.
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

from .layout import Layout

__all__ = ["build_stand_ins", "SLAVE_TEMPLATE"]

SLAVE_TEMPLATE = '''\
import pythonfmu
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

# pythonfmu 0.7's C wrapper re-executes this script at every fmi2Instantiate and then
# releases a reference to the module dict it only borrowed; keep one per execution,
# or a process that instantiates the FMU many times frees the dict (fmu_build.adapter
# does the same for the project's FMUs)
pythonfmu.__dict__.setdefault("_borrowed_module_dicts", []).append(globals())

INPUTS = {inputs!r}
OUTPUTS = {outputs!r}
PARAMETERS = {parameters!r}


class {model}(Fmi2Slave):
    """Stand-in with the ports of {model} and no physics."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fail_at_s = -1.0
        self.register_variable(Real("fail_at_s", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable,
                                    description="refuse steps from this time on (<0: never)"))
        for name in INPUTS + OUTPUTS + PARAMETERS:
            setattr(self, name, 0.0)
        for name in PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        for name in INPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in OUTPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        if 0.0 <= self.fail_at_s <= current_time:
            self.log(f"stand-in {model} refuses the step at t = {{current_time:g}} s",
                     Fmi2Status.error)
            return False
        # pass-through: output k copies input k (cyclically), so values cross the boundary
        for k, name in enumerate(OUTPUTS):
            if INPUTS:
                setattr(self, name, getattr(self, INPUTS[k % len(INPUTS)]))
        return True
'''


def build_stand_ins(
    layout: Layout,
    out_dir: str | Path | None = None,
    *,
    extra_outputs: dict[str, tuple[str, ...]] | None = None,
    parameters: dict[str, tuple[str, ...]] | None = None,
) -> dict[str, Path]:
    """Build one stand-in FMU per layout component, named after its ``source`` file.

    ``extra_outputs`` adds outputs a component does not expose through a connection
    (e.g. ``{"engine": ("fuel_rate",)}``); ``parameters`` adds Real parameters that do
    nothing (so that start values meant for the real FMU are accepted). Returns
    component name -> FMU path.
    """
    from pythonfmu import FmuBuilder

    from fmu_build.front import add_front

    out_dir = Path(out_dir or tempfile.mkdtemp(prefix="stand_ins_"))
    out_dir.mkdir(parents=True, exist_ok=True)
    extra_outputs = extra_outputs or {}
    parameters = parameters or {}
    paths = {}
    for comp in layout.components.values():
        model = Path(comp.source).stem
        outputs = tuple(dict.fromkeys(comp.outputs + extra_outputs.get(comp.name, ())))
        text = SLAVE_TEMPLATE.format(model=model, inputs=list(comp.inputs),
                                     outputs=list(outputs),
                                     parameters=list(parameters.get(comp.name, ())))
        # pythonfmu imports the script by its file name, and a process keeps the first
        # module of a name: stand-ins with other ports need another name
        digest = hashlib.sha256(text.encode()).hexdigest()[:10]
        script = out_dir / "scripts" / f"standin_{model.lower()}_{digest}.py"
        script.parent.mkdir(exist_ok=True)
        script.write_text(text)
        # the same front over pythonfmu's wrapper as the project's FMUs: without it a
        # process that loaded a stand-in could abort in exit() (fmu_build.front)
        paths[comp.name] = add_front(Path(FmuBuilder.build_FMU(script, dest=out_dir)))
    return paths
