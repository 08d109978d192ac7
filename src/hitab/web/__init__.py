"""The web trainer: a page served on the demonstrator's own machine, talking to one ``Session``."""
