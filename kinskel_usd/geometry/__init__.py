"""The geometry core: numpy/scipy functions on vertex and triangle arrays.

No module here knows a file format or a USD type.
"""
