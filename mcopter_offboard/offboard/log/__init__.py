"""What a flight leaves behind: the columnar flight log (flight.npz, crash-safe chunks,
meta.json), each cycle's row, and the attitude response identified from a log.
"""
