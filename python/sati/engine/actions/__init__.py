"""The manipulation actions of the paper, one module each; they run inside an ActionContext."""
