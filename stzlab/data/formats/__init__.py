"""The file formats ``stzlab.data.read`` knows, one module each, and their registry.

``registry`` (``Format``: name, probe, reader, chunk reader; registration and sniffing
order), ``source`` (opening a path, gzip, the first 4 KiB a probe sees), ``sniff``
(the format of a file from its content) and the readers: ``look`` (Penn State binary),
``xlook_ascii``, ``text`` (reduced CSV/TSV), ``generic`` (CSV/TSV with a column map) and
``parquet``. They import the shared ``data.columns``/``data.meta`` below them and nothing
of ``data``'s top (tests/test_architecture.py).
"""
