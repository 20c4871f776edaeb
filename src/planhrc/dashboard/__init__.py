"""The operator dashboard: a local web page that shows and steers the cooperation (extra ``dashboard``)."""
