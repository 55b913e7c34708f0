"""The MCAP log: the writer (records -> channels), the reader (whole, torn tail or corrupt) and the
live stream to Foxglove."""
