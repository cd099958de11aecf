// placeholder: filled in by the geometry issue's work in progress
