"""What a solve leaves for people to look at: labelled top and side views, the drawing of the
search graph's best branches, and the HTML report (``scripts/solve.py --render / --report``)."""
