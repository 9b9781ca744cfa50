"""User problem class → discretised Pyomo DAE model."""

from pyomo_robocop.model.transcription import Point, Transcription, transcribe

__all__ = ["Point", "Transcription", "transcribe"]
