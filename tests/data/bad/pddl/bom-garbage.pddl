§¶ garbage ☃ )))(((
