"""``kac-bench sweep``: a table protocol (Table II or III) over a grid of settings.

``config`` reads and checks the TOML file, ``run`` runs (or resumes) every
cell and writes the summaries, ``plots`` draws them.
"""
