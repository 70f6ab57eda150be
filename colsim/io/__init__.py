"""Reading and writing results: the HDF5 results file, its checkpoint, and the TOML text of a scene."""

from __future__ import annotations

from .checkpoint import Resumable, load_checkpoint
from .hdf5 import WriterHDF5
from .results_file import ResultsFile, read_results
from .toml_text import dumps as toml_dumps

__all__ = ["WriterHDF5", "ResultsFile", "read_results", "load_checkpoint", "Resumable", "toml_dumps"]
