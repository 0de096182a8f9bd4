"""gcnsim: performance modelling and shader analysis for AMD GCN GPUs.

Data flows one way (see gcnsim/api.py):
source -> CompiledKernel -> Program -> Occupancy / Emulator -> Timing -> Report.
"""
__version__ = "0.1.0"
# Bumped whenever the timing model's results may change; baselines and caches key on it.
MODEL_VERSION = "0.1"
