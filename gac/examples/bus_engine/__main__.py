"""`python -m gac.examples.bus_engine`: rewrite the example's model and choice files."""

from gac.examples.bus_engine import write

for path in write():
    print(path)
