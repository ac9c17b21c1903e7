"""SimPy processes of the plant: source, scanner, knowledge repository, buffer,
fingerprinter, patching robots (5.1), turners, storages."""
