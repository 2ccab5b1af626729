"""The compiled control laws, one module per controller (signature in
:mod:`quadtrack.controllers.base`)."""
