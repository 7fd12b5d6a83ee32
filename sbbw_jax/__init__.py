"""sbbw_jax: a differentiable JAX implementation of the Jo & Massaquoi (2006) SBBW walking model."""

from importlib.metadata import PackageNotFoundError, version

from . import _xla_cpu

_xla_cpu.apply()  # before any submodule creates an array (JAX reads XLA_FLAGS once)

# isort: split

from .dynamics import ContinuousState as ContinuousState
from .dynamics import vector_field as vector_field
from .metrics import gait_metrics as gait_metrics
from .param_io import load_params as load_params
from .param_io import save_params as save_params
from .param_io import shipped_sets as shipped_sets
from .params import Config as Config
from .params import ModelParams as ModelParams
from .params import paper_params as paper_params
from .params import with_config as with_config
from .provenance import provenance as provenance
from .simulate import rollout as rollout
from .simulate import simulate as simulate
from .solver import LinearlyImplicitEuler as LinearlyImplicitEuler
from .state import ModelState as ModelState
from .state import initial_state as initial_state
from .step import Drive as Drive
from .step import StepOutput as StepOutput
from .step import step as step

try:
    __version__ = version("sbbw_jax")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0"
