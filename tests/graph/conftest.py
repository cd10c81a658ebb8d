import pathlib
import sys

# importlib import mode does not put test directories on sys.path; the shared
# generators of the graph and percolation tests live beside this file.
_here = str(pathlib.Path(__file__).parent)
if _here not in sys.path:
    sys.path.insert(0, _here)
