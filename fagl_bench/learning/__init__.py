"""Networks, replay and the Double-DQN trainer shared by the learned methods."""
