"""A controller kept outside flexbed and run on its scenarios as a plug-in."""
