// placeholder: filled in by the contact issue's work in progress
