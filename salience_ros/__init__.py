"""salience_ros: online SeqSLAM place recognition with UCS-learned image-region salience."""

__version__ = "0.1.0"
