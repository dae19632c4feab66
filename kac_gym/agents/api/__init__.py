"""The agents' Python API: BaseAgent, the three agents, the controls, presets, logging, model files."""
