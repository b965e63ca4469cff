"""adonis_drake: Adonis dances the Macarena (Mataric, Zordan & Mason 1998), rebuilt on Drake."""

__version__ = "0.1.0"
